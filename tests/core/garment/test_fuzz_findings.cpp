// Inputs the fuzzers (tests/fuzz) found mishandled by the garment loaders, each rebuilt here; the
// sanitizer build (POINTDRAPE_SANITIZE) is what turns the undefined-behaviour ones into failures.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "core/garment/cloth3d.h"
#include "core/util/files.h"
#include "tests/mat5_compress.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

// A .pc2 cache of 0 frames reads as an empty cache (it used to memcpy from a null pointer:
// undefined behaviour, reported by UBSan).
namespace {
// A 2-frame info.mat's content as write_cloth3d_info writes it, with one garment.
pd::Cloth3dInfo two_frame_info(const std::string& garment) {
  pd::Cloth3dInfo info;
  info.num_frames = 2;
  info.poses.assign(2 * 72, 0.1f);
  info.shape.assign(10, 0.0f);
  info.trans.assign(2 * 3, 0.0f);
  info.garments = {garment};
  return info;
}
}  // namespace

TEST(GarmentFuzzFindings, PointCacheOfZeroFramesReadsEmpty) {
  const TempDir tmp("pd_fuzz_findings_pc2");
  const std::string path = (tmp.dir / "empty.pc2").string();
  std::string b("POINTCACHE2\0", 12);
  const int32_t version = 1, points = 3, frames = 0;
  const float start = 0, rate = 1;
  for (const void* field : {static_cast<const void*>(&version), static_cast<const void*>(&points),
                            static_cast<const void*>(&start), static_cast<const void*>(&rate),
                            static_cast<const void*>(&frames)})
    b.append(static_cast<const char*>(field), 4);
  pd::write_file_atomic(path, b);
  const pd::PointCache c = pd::read_point_cache(path);
  EXPECT_EQ(c.num_points, 3);
  EXPECT_EQ(c.num_frames, 0);
  EXPECT_TRUE(c.xyz.empty());
}

// An info.mat whose first array declares 3 GB of dims in a 2 KB file is refused before anything is
// allocated (the libmatio reader of the time allocated and cleared the declared dims first: over a
// second to fail).
TEST(GarmentFuzzFindings, InfoMatDeclaringHugeDimsIsRefusedBeforeItIsRead) {
  const TempDir tmp("pd_fuzz_findings_mat");
  const std::string path = (tmp.dir / "info.mat").string();
  pd::write_cloth3d_info(path, two_frame_info("Top"));
  EXPECT_EQ(pd::read_cloth3d_info(path).num_frames, 2);  // as written: fine
  std::string b = pd::read_file(path);
  // The first element is the struct (miMATRIX = 14); its second subelement is the dims (miINT32).
  uint32_t type;
  std::memcpy(&type, b.data() + 128, 4);
  ASSERT_EQ(type, 14u);
  const size_t dims_tag = 128 + 8 + 16;  // element tag, then the 16-byte array flags subelement
  uint32_t dims_type;
  std::memcpy(&dims_type, b.data() + dims_tag, 4);
  ASSERT_EQ(dims_type, 5u);  // miINT32
  const uint32_t huge = 3113851296u;
  std::memcpy(&b[dims_tag + 4], &huge, 4);
  pd::write_file_atomic(path, b);
  const std::string e = pd_test::error_of([&] { (void)pd::read_cloth3d_info(path); });
  EXPECT_NE(e.find(path + ": corrupt MATLAB .mat file (array at byte 128: its dims declares 3113851296 bytes, the array holds "),
            std::string::npos)
      << e;
}

namespace {

// A 2-frame info.mat as write_cloth3d_info writes it, with the dims of the struct field 'trans'
// (3, 2) replaced by (3113851296, 63): 196 billion doubles, 1.5 TB, in a 2 KB file (the
// cloth3d_info fuzz target's second finding: a field nested in the 'info' struct, which the
// top-level tag check did not reach; libmatio asked malloc for the 1.5 TB before reading the data).
// A dim is a signed int32: 3113851296 is -1181116000.
std::string info_mat_with_huge_field_dims(const std::string& path, uint32_t rows = 3113851296u) {
  pd::write_cloth3d_info(path, two_frame_info("Top"));
  std::string b = pd::read_file(path);
  // The dims subelement of 'trans': miINT32 (5), 8 bytes, 3, 2 (the only (3, 2) array).
  const uint32_t dims[4] = {5, 8, 3, 2};
  const std::string pattern(reinterpret_cast<const char*>(dims), sizeof dims);
  const size_t at = b.find(pattern);
  EXPECT_NE(at, std::string::npos);
  EXPECT_EQ(b.find(pattern, at + 1), std::string::npos);
  if (at == std::string::npos) return b;
  const uint32_t huge[2] = {rows, 63u};
  std::memcpy(&b[at + 8], huge, sizeof huge);
  return b;
}

}  // namespace

TEST(GarmentFuzzFindings, InfoMatFieldDeclaringHugeDimsIsRefusedBeforeItIsRead) {
  const TempDir tmp("pd_fuzz_findings_mat_field");
  const std::string path = (tmp.dir / "info.mat").string();
  pd::write_file_atomic(path, info_mat_with_huge_field_dims(path));
  std::string e = pd_test::error_of([&] { (void)pd::read_cloth3d_info(path); });
  // The field's array (the struct's third field, 'trans'), inside the struct at byte 128.
  EXPECT_NE(e.find(path + ": corrupt MATLAB .mat file (field 2 at byte "), std::string::npos) << e;
  EXPECT_NE(e.find(" (in array at byte 128): its dimension 0 is -1181116000"), std::string::npos) << e;
  // A positive 2e9 x 63: the values against the data that holds them (6 doubles).
  pd::write_file_atomic(path, info_mat_with_huge_field_dims(path, 2000000000u));
  e = pd_test::error_of([&] { (void)pd::read_cloth3d_info(path); });
  EXPECT_NE(e.find(" (in array at byte 128): its real part holds 48 bytes of type 9 for dims of 126000000000 values"),
            std::string::npos)
      << e;
}

// The same struct inside a zlib-compressed element (miCOMPRESSED, as MATLAB writes by default):
// inflated and walked the same way. The uncorrupted file, compressed, still reads.
TEST(GarmentFuzzFindings, CompressedInfoMatIsCheckedInsideAndStillReads) {
  const TempDir tmp("pd_fuzz_findings_mat_z");
  const std::string path = (tmp.dir / "info.mat").string();
  const std::string bad = info_mat_with_huge_field_dims(path);
  const std::string good = pd::read_file(path);  // as written, before the corruption
  pd::write_file_atomic(path, pd_test::compress_mat5_body(good));
  const pd::Cloth3dInfo ok = pd::read_cloth3d_info(path);
  EXPECT_EQ(ok.num_frames, 2);
  EXPECT_EQ(ok.garments, (std::vector<std::string>{"Top"}));
  pd::write_file_atomic(path, pd_test::compress_mat5_body(bad));
  const std::string e = pd_test::error_of([&] { (void)pd::read_cloth3d_info(path); });
  EXPECT_NE(e.find("(in array at byte 0 (in the compressed element at byte 128)): its dimension 0 is -1181116000"), std::string::npos)
      << e;
}

// A file without a v5 header was read by libmatio as MATLAB v4, whose record header declares the
// name's length, allocated before reading (the cloth3d_info target's third finding: a 174-byte file
// declaring a 775 MB name, over 1 s under ASan), in a byte order it took from the type's M digit (a
// 133-byte file whose name length read as 1493172224). CLOTH3D writes v5: v4 files, well-formed or
// not, either byte order, are one clear error, read no further than the header.
TEST(GarmentFuzzFindings, MatlabV4FilesAreAClearError) {
  const TempDir tmp("pd_fuzz_findings_mat4");
  const std::string path = (tmp.dir / "info.mat").string();
  auto v4 = [](uint32_t type, uint32_t rows, uint32_t cols, uint32_t namlen, const std::string& rest) {
    const uint32_t h[5] = {type, rows, cols, 0, namlen};
    return std::string(reinterpret_cast<const char*>(h), sizeof h) + rest;
  };
  auto be = [](uint32_t v) { return __builtin_bswap32(v); };
  for (const std::string& b :
       {v4(0, 0, 0x4d000000u, 775233602u, std::string(154, 'x')),
        v4(0, 100000, 100000, 6, std::string("poses\0", 6) + std::string(200, '\0')),
        v4(0, 72, 1, 6, std::string("poses\0", 6) + std::string(72 * 8, '\0')),
        v4(be(1), 0, be(6), be(89), std::string(113, 'x')),
        v4(be(1000), be(72), be(1), be(6), std::string("poses\0", 6) + std::string(72 * 8, '\0'))}) {
    pd::write_file_atomic(path, b);
    const std::string e = pd_test::error_of([&] { (void)pd::read_cloth3d_info(path); });
    EXPECT_NE(e.find(path + ": not a MATLAB v5 .mat file (no 'IM' or 'MI' byte-order mark at byte 126; MATLAB v4 files are not read)"),
              std::string::npos)
        << e;
  }
}

// The cloth3d_info fuzz target's third finding (the whole-suite sanitizer run of 2026-12-22): a
// character array whose data subelement declares far more bytes than the array holds; matio
// allocated and cleared the 822 MB (11 s under ASan) before failing. Its data must fit the array.
TEST(GarmentFuzzFindings, AnArraysDataDeclaringMoreThanTheArrayHoldsIsRefused) {
  const TempDir tmp("pd_fuzz_findings_mat_data");
  const std::string path = (tmp.dir / "info.mat").string();
  pd::write_cloth3d_info(path, two_frame_info("Trousers"));
  std::string b = pd::read_file(path);
  EXPECT_NO_THROW((void)pd::read_cloth3d_info(path));
  // The garment's fabric name ('cotton', a 1 x 6 char array): its 6 bytes of UTF-8 right behind a
  // tag that declares 6 bytes.
  const size_t at = b.find("cotton");
  ASSERT_NE(at, std::string::npos);
  ASSERT_GE(at, 8u);
  uint32_t n;
  std::memcpy(&n, &b[at - 4], 4);
  ASSERT_EQ(n, 6u);
  const uint32_t huge = 822083590u;
  std::memcpy(&b[at - 4], &huge, 4);
  pd::write_file_atomic(path, b);
  const std::string e = pd_test::error_of([&] { (void)pd::read_cloth3d_info(path); });
  // The fabric: field 0 of the garment (field 0 of 'outfit', field 4 of 'info').
  EXPECT_NE(e.find(path + ": corrupt MATLAB .mat file (field 0 at byte "), std::string::npos) << e;
  EXPECT_NE(e.find("(in field 4 at byte "), std::string::npos) << e;
  EXPECT_NE(e.find("its real part declares 822083590 bytes, the array holds 8 after its tag"), std::string::npos) << e;
}

// The cloth3d_info fuzz target's fourth finding (its 20 s re-run after the fix above): an array
// whose flags subelement declares 136 bytes instead of 8. matio reads the flags as a fixed 16 bytes
// and the dims right behind them, whatever the tag says, so it saw other dims than the walker did
// and asked calloc for 1.5e13 struct fields (ASan: allocation-size-too-big). The flags must be 8
// bytes of miUINT32 and the dims a full miINT32 element, as every writer writes them.
TEST(GarmentFuzzFindings, ArrayFlagsOfAnotherSizeOrTypeAreRefused) {
  const TempDir tmp("pd_fuzz_findings_mat_flags");
  const std::string path = (tmp.dir / "info.mat").string();
  pd::write_cloth3d_info(path, two_frame_info("Top"));
  const std::string good = pd::read_file(path);
  ASSERT_NO_THROW((void)pd::read_cloth3d_info(path));
  // The top-level array (the struct 'info') starts at byte 128: its tag, then the flags' tag.
  uint32_t tag[4];
  std::memcpy(tag, &good[128], sizeof tag);
  ASSERT_EQ(tag[0], 14u);  // miMATRIX
  ASSERT_EQ(tag[2], 6u);   // miUINT32
  ASSERT_EQ(tag[3], 8u);
  auto refused_with = [&](uint32_t type, uint32_t bytes, const std::string& expect) {
    std::string b = good;
    std::memcpy(&b[136], &type, 4);
    std::memcpy(&b[140], &bytes, 4);
    pd::write_file_atomic(path, b);
    const std::string e = pd_test::error_of([&] { (void)pd::read_cloth3d_info(path); });
    EXPECT_NE(e.find(path + ": corrupt MATLAB .mat file (array at byte 128"), std::string::npos) << e;
    EXPECT_NE(e.find(expect), std::string::npos) << e;
  };
  // Declaring more bytes: what sits behind the 8 real ones (the dims) is then taken as flags.
  refused_with(6, 136, "its array flags are 136 bytes of type 6 (expected 8 bytes of miUINT32)");
  refused_with(6, 0, "");  // an empty flags element: the dims are read as flags, refused one way or another
  refused_with(9, 8, "its array flags are 8 bytes of type 9 (expected 8 bytes of miUINT32)");
  // The dims element of another type (miDOUBLE for miINT32): its tag at byte 152.
  std::string b = good;
  uint32_t dims_type;
  std::memcpy(&dims_type, &b[152], 4);
  ASSERT_EQ(dims_type, 5u);
  const uint32_t dbl = 9;
  std::memcpy(&b[152], &dbl, 4);
  pd::write_file_atomic(path, b);
  const std::string e = pd_test::error_of([&] { (void)pd::read_cloth3d_info(path); });
  EXPECT_NE(e.find("its dims are 8 bytes of type 9 (expected two or more miINT32)"), std::string::npos) << e;
}

// The cloth3d_info fuzz target's fifth finding (its 10-minute re-run after the flags fix): a
// 'gender' of a double out of int's range; converting it to int was undefined behaviour (UBSan).
// CLOTH3D writes 0 or 1; anything else is a clear error naming the field.
TEST(GarmentFuzzFindings, AGenderOtherThanZeroOrOneIsRefused) {
  const TempDir tmp("pd_fuzz_findings_mat_gender");
  const std::string path = (tmp.dir / "info.mat").string();
  pd::Cloth3dInfo info = two_frame_info("Top");
  info.gender = 1;
  pd::write_cloth3d_info(path, info);
  EXPECT_EQ(pd::read_cloth3d_info(path).gender, 1);
  const std::string good = pd::read_file(path);
  // The gender's one double, 1.0: the only 1.0 in the file (poses 0.1, shape and trans 0).
  const double one = 1.0;
  const std::string pattern(reinterpret_cast<const char*>(&one), 8);
  const size_t at = good.find(pattern);
  ASSERT_NE(at, std::string::npos);
  ASSERT_EQ(good.find(pattern, at + 1), std::string::npos);
  for (double bad : {1e300, -3e9, 0.5, 2.0}) {
    std::string b = good;
    std::memcpy(&b[at], &bad, 8);
    pd::write_file_atomic(path, b);
    const std::string e = pd_test::error_of([&] { (void)pd::read_cloth3d_info(path); });
    char got[32];
    std::snprintf(got, sizeof got, "%.6g", bad);
    EXPECT_NE(e.find(path + ": field 'gender': expected 0 (female) or 1 (male), got " + std::string(got)), std::string::npos)
        << bad << ": " << e;
  }
}

// The cloth3d_info fuzz target's sixth finding (a timeout: 2.4 GB asked of malloc): the struct
// 'info' declaring 98 bytes, only its header, with its 5 fields behind it. The walk checked the 98
// bytes, then took the fields for top-level elements; matio reads a struct's fields one after
// another whatever its byte count says, and the first declared (9, 134217733) int16 values. A
// struct's fields (and a cell array's cells) must all lie inside it.
TEST(GarmentFuzzFindings, AStructsFieldsMustLieInsideIt) {
  const TempDir tmp("pd_fuzz_findings_mat_fields");
  const std::string path = (tmp.dir / "info.mat").string();
  pd::write_cloth3d_info(path, two_frame_info("Top"));
  const std::string good = pd::read_file(path);
  uint32_t n;
  std::memcpy(&n, &good[132], 4);  // the struct's byte count
  ASSERT_GT(n, 200u);
  // Its header: flags (16), dims (16), name "info" (8), field name length (8), 5 names of 8 (48).
  for (uint32_t cut : {96u, 104u, n - 8}) {
    std::string b = good;
    std::memcpy(&b[132], &cut, 4);
    pd::write_file_atomic(path, b);
    const std::string e = pd_test::error_of([&] { (void)pd::read_cloth3d_info(path); });
    EXPECT_NE(e.find(path + ": corrupt MATLAB .mat file (array at byte 128"), std::string::npos) << cut << ": " << e;
    EXPECT_TRUE(e.find(": declares dims (1, 1) x 5 fields in ") != std::string::npos ||
                e.find(": its field 4 declares ") != std::string::npos)
        << cut << ": " << e;
  }
  // A field that is not an array.
  std::string b = good;
  const uint32_t other = 9;
  std::memcpy(&b[128 + 8 + 96], &other, 4);
  pd::write_file_atomic(path, b);
  const std::string e = pd_test::error_of([&] { (void)pd::read_cloth3d_info(path); });
  EXPECT_NE(e.find("its field 0 is an element of type 9 (expected an array, miMATRIX)"), std::string::npos) << e;
}

// A sparse array is not sized by its dims; libmatio allocated what its row indices', column
// indices' and values' tags declared. CLOTH3D has none: a sparse variable (here behind 'info', its
// row indices declaring 2 GB) is a clear error before its indices are looked at.
TEST(GarmentFuzzFindings, ASparseArrayIsAClearError) {
  const TempDir tmp("pd_fuzz_findings_mat_sparse");
  const std::string path = (tmp.dir / "info.mat").string();
  pd::write_cloth3d_info(path, two_frame_info("Top"));
  std::string b = pd::read_file(path);
  const size_t at = b.size();
  auto put = [&](std::initializer_list<uint32_t> words) {
    for (uint32_t w : words) b.append(reinterpret_cast<const char*>(&w), 4);
  };
  put({14, 48});                  // miMATRIX of 48 bytes
  put({6, 8, 5, 1});              // flags: class 5 (sparse), nzmax 1
  put({5, 8, 2, 2});              // dims 2 x 2
  put({(2u << 16) | 1u, 0x7073});  // name "sp" (small element)
  put({5, 0x7fffff00u});          // row indices: 2 GB declared
  pd::write_file_atomic(path, b);
  const std::string e = pd_test::error_of([&] { (void)pd::read_cloth3d_info(path); });
  EXPECT_NE(e.find(path + ": corrupt MATLAB .mat file (array at byte " + std::to_string(at) +
                   ": it is a sparse array (class 5), which is not read)"),
            std::string::npos)
      << e;
}

// The cloth3d_info fuzz target's 10-minute re-run after the v4 fix: the struct 'info''s dims
// declaring 9 bytes. matio takes 9 / 4 = 2 dims and looks for the name right behind their 8 bytes;
// the walk, padding 9 to 16, looked 8 bytes later, and matio went on to read other elements than
// the walk checked (a 2 KB file: a timeout in malloc). Every subelement whose size matio does not
// take from its tag must be what writers write: dims a multiple of 4 bytes, the struct's field
// name length a small miINT32 element, its names one miINT8 element of whole names.
TEST(GarmentFuzzFindings, SubelementsMustBeWhatTheFormatSays) {
  const TempDir tmp("pd_fuzz_findings_mat_subs");
  const std::string path = (tmp.dir / "info.mat").string();
  pd::write_cloth3d_info(path, two_frame_info("Top"));
  const std::string good = pd::read_file(path);
  // The struct 'info' at byte 128: tag (8), flags (16), dims tag at 152 with 8 bytes of dims,
  // name "info" small at 168, field name length small at 176, field names tag at 184.
  auto word = [&](size_t at) {
    uint32_t w;
    std::memcpy(&w, &good[at], 4);
    return w;
  };
  ASSERT_EQ(word(152), 5u);
  ASSERT_EQ(word(156), 8u);
  ASSERT_EQ(word(176), (4u << 16) | 5u);
  ASSERT_EQ(word(184), 1u);
  auto refused = [&](size_t at, uint32_t value, const std::string& expect) {
    std::string b = good;
    std::memcpy(&b[at], &value, 4);
    pd::write_file_atomic(path, b);
    const std::string e = pd_test::error_of([&] { (void)pd::read_cloth3d_info(path); });
    EXPECT_NE(e.find(path + ": corrupt MATLAB .mat file (array at byte 128: " + expect), std::string::npos) << e;
  };
  refused(156, 9, "its dims are 9 bytes of type 5 (expected two or more miINT32)");
  refused(156, 4, "its dims are 4 bytes of type 5");
  // The name length as a full element (its tag's second word, the 8, then read as its byte count):
  // refused, whichever of its neighbours the walk then finds wrong first.
  refused(176, 5, "its field");
  refused(188, word(188) + 1, "its field names are 41 bytes of type 1 for names of 8 bytes");
  refused(184, 9, "its field names are 40 bytes of type 9");
}

// The cloth3d_info fuzz target's last finding under the libmatio reader, kept in
// tests/fuzz/findings/ with any later ones: libmatio asked calloc for 0xffffffffa0000000 bytes, a
// negative int32 sign-extended to a size. Every kept input is a clear error naming the file (under
// the sanitizer build: with no report).
TEST(GarmentFuzzFindings, TheKeptFuzzInputsAreClearErrors) {
  const TempDir tmp("pd_fuzz_findings_kept");
  int n = 0;
  for (const auto& f : std::filesystem::directory_iterator(std::string(PD_SOURCE_DIR) + "/tests/fuzz/findings")) {
    if (f.path().filename().string().rfind("cloth3d_info-", 0) != 0) continue;
    const std::string path = (tmp.dir / "info.mat").string();
    pd::write_file_atomic(path, pd::read_file(f.path().string()));
    const std::string e = pd_test::error_of([&] { (void)pd::read_cloth3d_info(path); });
    EXPECT_EQ(e.rfind(path + ": ", 0), 0u) << f.path() << ": " << e;
    ++n;
  }
  EXPECT_GE(n, 1);
}
