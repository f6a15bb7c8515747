// Malformed inputs to the torch-free loaders (npy/npz, zip, PLY, OBJ, files): each gives a
// pd::Error naming the file (and the array or entry), never a crash or an allocation of
// the declared size. All inputs are generated here.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/io/keypoints.h"
#include "core/io/npz.h"
#include "core/io/obj.h"
#include "core/io/ply.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "tests/test_util.h"

using pd_test::error_of;
#include "tests/temp_dir.h"

namespace fs = std::filesystem;

namespace {

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// A .npy v1.0 file with the given header fields and raw data bytes (the header is not validated).
std::string raw_npy(const std::string& descr, bool fortran, const std::string& shape, const std::string& data) {
  std::string header = "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") +
                       ", 'shape': " + shape + ", }";
  header.append((64 - (10 + header.size() + 1) % 64) % 64, ' ');
  header.push_back('\n');
  std::string out = "\x93NUMPY\x01";
  out.push_back('\0');
  out.push_back(static_cast<char>(header.size() & 0xff));
  out.push_back(static_cast<char>(header.size() >> 8));
  return out + header + data;
}

void put32(std::string& b, size_t at, uint32_t v) {
  for (int k = 0; k < 4; ++k) b[at + k] = static_cast<char>((v >> (8 * k)) & 0xff);
}

}  // namespace

TEST(LoaderRobust, NpyShapeWhoseByteCountOverflowsIsAClearErrorNamingFileAndArray) {
  // (1537228672809129302, 3) float32: 12 bytes per row wrap the byte count to 8 in 64 bits.
  const std::string npy = raw_npy("<f4", true, "(1537228672809129302, 3)", std::string(8, '\0'));
  std::string e = error_of([&] { pd::parse_npy(npy, "x.npy"); });
  EXPECT_NE(e.find("x.npy"), std::string::npos) << e;
  EXPECT_NE(e.find("overflows"), std::string::npos) << e;
  // Inside a body-like archive: the message names the file and the entry.
  const std::string dir = process_temp_dir("pd_loader_robust_overflow");
  pd::write_file_atomic(dir + "/body.npz", pd::serialize_zip({{"v_template.npy", npy}}));
  e = error_of([&] { pd::read_npz(dir + "/body.npz"); });
  EXPECT_NE(e.find("body.npz"), std::string::npos) << e;
  EXPECT_NE(e.find("v_template"), std::string::npos) << e;
  // Every dim overflowing on its own, C order, and a product that only overflows with the item size.
  EXPECT_NE(error_of([&] { pd::parse_npy(raw_npy("<f8", false, "(4611686018427387904, 4611686018427387904)", ""), "y"); })
                .find("overflows"),
            std::string::npos);
  EXPECT_NE(error_of([&] { pd::parse_npy(raw_npy("<f8", false, "(2305843009213693952,)", ""), "y"); }).find("overflows"),
            std::string::npos);
}

TEST(LoaderRobust, NpyDeclaredSizeIsCheckedAgainstTheBytesPresent) {
  std::string e = error_of([&] { pd::parse_npy(raw_npy("<f4", true, "(1000000, 3)", std::string(16, '\0')), "t.npy"); });
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  EXPECT_NE(e.find("12000000"), std::string::npos) << e;
  // Malformed dims and absurd item sizes.
  EXPECT_NE(error_of([&] { pd::parse_npy(raw_npy("<f4", false, "(1e5, 3)", ""), "m.npy"); }), "");
  EXPECT_NE(error_of([&] { pd::parse_npy(raw_npy("<f4", false, "(-1, 3)", ""), "m.npy"); }).find("negative"),
            std::string::npos);
  EXPECT_NE(error_of([&] { pd::parse_npy(raw_npy("<f99999999999", false, "(1,)", ""), "m.npy"); }).find("dtype"),
            std::string::npos);
  // A well-formed Fortran array still reorders to C order.
  std::string data;
  for (float v : {1.f, 2.f, 3.f, 4.f, 5.f, 6.f}) data.append(reinterpret_cast<const char*>(&v), 4);
  pd::NpyArray a = pd::parse_npy(raw_npy("<f4", true, "(2, 3)", data), "f.npy");
  EXPECT_EQ(a.to_floats(), (std::vector<float>{1, 3, 5, 2, 4, 6}));
  // An array built in code with fewer bytes than its shape: an error, not an over-read.
  pd::NpyArray short_array = pd::NpyArray::from_floats({1.f}, {4});
  EXPECT_NE(error_of([&] { short_array.to_floats(); }).find("fewer"), std::string::npos);
}

TEST(LoaderRobust, ZipDeclaredSizesAndOffsetsAreBoundedBeforeAllocation) {
  const std::string good = pd::serialize_npz({{"a", pd::NpyArray::from_floats({1, 2, 3}, {3})}});
  const size_t eocd = good.size() - 22;
  const size_t cd = static_cast<uint8_t>(good[eocd + 16]) | (static_cast<uint8_t>(good[eocd + 17]) << 8);
  // Deflate entry declaring 4 GiB from a few bytes: refused without allocating it.
  std::string b = good;
  b[cd + 10] = 8;
  put32(b, cd + 24, 0xfffffff0u);
  std::string e = error_of([&] { pd::parse_npz(b, "z.npz"); });
  EXPECT_NE(e.find("z.npz: entry 'a.npy'"), std::string::npos) << e;
  EXPECT_NE(e.find("corrupt zip entry"), std::string::npos) << e;
  // Central directory offset / local header offset past the end (no wrap-around).
  b = good;
  put32(b, eocd + 16, 0xfffffff0u);
  EXPECT_NE(error_of([&] { pd::parse_npz(b, "z.npz"); }).find("central directory"), std::string::npos);
  b = good;
  put32(b, cd + 42, 0xffffffe0u);
  EXPECT_NE(error_of([&] { pd::parse_npz(b, "z.npz"); }).find("local zip header"), std::string::npos);
  // 65535 entries declared in a directory of one.
  b = good;
  b[eocd + 10] = b[eocd + 8] = '\xff';
  b[eocd + 11] = b[eocd + 9] = '\xff';
  EXPECT_NE(error_of([&] { pd::parse_npz(b, "z.npz"); }).find("central directory"), std::string::npos);
  // A bit flip in the data: CRC mismatch, for npz and for any zip (libtorch archives).
  b = good;
  b[b.find("\x93NUMPY") + 70] ^= 0x10;
  EXPECT_NE(error_of([&] { pd::parse_npz(b, "z.npz"); }).find("CRC mismatch"), std::string::npos);
  EXPECT_NE(error_of([&] { pd::check_zip(b, "m.pt", "a model file"); }).find("CRC mismatch"), std::string::npos);
  EXPECT_EQ(error_of([&] { pd::check_zip(good, "m.pt", "a model file"); }), "");
  // Truncated archives of every length fail cleanly.
  for (size_t n = 0; n < good.size(); n += 7)
    EXPECT_NE(error_of([&] { pd::parse_npz(good.substr(0, n), "cut.npz"); }), "") << n;
}

TEST(LoaderRobust, DirectoryGivenAsAFileSaysSo) {
  const std::string dir = process_temp_dir("pd_loader_robust_dir");
  fs::create_directories(dir + "/body.npz");
  EXPECT_NE(error_of([&] { pd::read_file(dir + "/body.npz"); }).find("is a directory"), std::string::npos);
  std::string e = error_of([&] { pd::read_npz(dir + "/body.npz"); });
  EXPECT_NE(e.find("is a directory"), std::string::npos) << e;
  EXPECT_EQ(e.find("too short"), std::string::npos) << e;
  EXPECT_NE(error_of([&] { pd::read_obj(dir + "/body.npz"); }).find("is a directory"), std::string::npos);
  EXPECT_NE(error_of([&] { pd::read_points_ply(dir + "/body.npz"); }).find("is a directory"), std::string::npos);
}

TEST(LoaderRobust, PlyVertexCountIsCheckedAgainstTheFileSize) {
  const std::string dir = process_temp_dir("pd_loader_robust_ply");
  const std::string head = "ply\nformat binary_little_endian 1.0\n";
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  // A count far beyond the data: an error stating both, no allocation of 3e18 floats.
  write_bytes(dir + "/huge.ply", head + "element vertex 1000000000000000000\n" + xyz + "end_header\n" + std::string(24, '\0'));
  std::string e = error_of([&] { pd::read_points_ply(dir + "/huge.ply"); });
  EXPECT_NE(e.find("huge.ply"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  // A count that is not a number (was a raw "stoul").
  write_bytes(dir + "/nan.ply", head + "element vertex lots\n" + xyz + "end_header\n");
  e = error_of([&] { pd::read_points_ply(dir + "/nan.ply"); });
  EXPECT_NE(e.find("bad vertex count 'lots'"), std::string::npos) << e;
  write_bytes(dir + "/neg.ply", head + "element vertex -5\n" + xyz + "end_header\n");
  EXPECT_NE(error_of([&] { pd::read_points_ply(dir + "/neg.ply"); }).find("bad vertex count"), std::string::npos);
  // Other vertex layouts are refused rather than misread: double coordinates, an extra property.
  write_bytes(dir + "/dbl.ply", head + "element vertex 1\nproperty double x\nproperty double y\nproperty double z\n" +
                                    "end_header\n" + std::string(24, '\0'));
  EXPECT_NE(error_of([&] { pd::read_points_ply(dir + "/dbl.ply"); }).find("float x, y, z"), std::string::npos);
  std::string data(16 * 2, '\0');
  float p[4] = {1, 2, 3, 0}, q[4] = {4, 5, 6, 0};
  std::memcpy(&data[0], p, 16);
  std::memcpy(&data[16], q, 16);
  write_bytes(dir + "/extra.ply", head + "element vertex 2\n" + xyz + "property float intensity\nend_header\n" + data);
  EXPECT_EQ(pd::read_points_ply(dir + "/extra.ply"), (std::vector<float>{1, 2, 3, 4, 5, 6}));
  // NaN coordinates are an error naming the vertex.
  const float bad[3] = {0, std::numeric_limits<float>::quiet_NaN(), 0};
  write_bytes(dir + "/nanpt.ply", head + "element vertex 1\n" + xyz + "end_header\n" +
                                      std::string(reinterpret_cast<const char*>(bad), 12));
  EXPECT_NE(error_of([&] { pd::read_points_ply(dir + "/nanpt.ply"); }).find("vertex 0"), std::string::npos);
}

TEST(LoaderRobust, ObjBadIndicesAndNumbersNameTheLine) {
  EXPECT_NE(error_of([&] { pd::mesh_from_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n", "m.obj"); })
                .find("m.obj:4"),
            std::string::npos);
  EXPECT_NE(error_of([&] { pd::mesh_from_obj("v 0 0 nan\n", "m.obj"); }).find("m.obj:1"), std::string::npos);
  EXPECT_NE(error_of([&] { pd::mesh_from_obj("v 0 0 1e39\n", "m.obj"); }).find("finite"), std::string::npos);
  EXPECT_NE(error_of([&] { pd::mesh_from_obj("", "m.obj"); }).find("no vertices"), std::string::npos);
}

TEST(LoaderRobust, OpenPoseFileWithThousandsOfPeopleIsRefused) {
  std::string people;
  std::string one = "{\"pose_keypoints_2d\": [";
  for (int i = 0; i < 75; ++i) one += (i ? ",1" : "1");
  one += "]}";
  for (int i = 0; i < 1001; ++i) people += (i ? "," : "") + one;
  std::string e = error_of([&] { pd::parse_openpose_json("{\"people\": [" + people + "]}", "k.json"); });
  EXPECT_NE(e.find("k.json: people"), std::string::npos) << e;
  EXPECT_NE(e.find("limit of 1000"), std::string::npos) << e;
  EXPECT_EQ(pd::parse_openpose_json("{\"people\": [" + one + "]}", "k.json").size(), 1u);
}
