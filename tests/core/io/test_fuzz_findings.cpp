// Inputs the fuzzers (tests/fuzz) found mishandled by the I/O loaders, each rebuilt here; the
// sanitizer build (POINTDRAPE_SANITIZE) is what turns the undefined-behaviour ones into failures.
#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "core/io/npz.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"
#ifdef PD_TEST_HAVE_IMAGE
#include "core/io/image.h"
#endif

namespace {

std::string npy_bytes(const std::string& descr, const std::string& shape, const std::string& payload) {
  std::string h = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + shape + ", }";
  h += std::string((64 - (10 + h.size() + 1) % 64) % 64, ' ') + "\n";
  std::string b = "\x93NUMPY\x01";
  b += '\0';
  b += char(h.size() & 0xff);
  b += char(h.size() >> 8);
  return b + h + payload;
}


#ifdef PD_TEST_HAVE_IMAGE
// An 8x8 JPEG as OpenCV writes it (baseline, one scan); `sof` is where its frame header starts.
std::string small_jpeg(const TempDir& tmp, size_t* sof) {
  pd::ImageU8 img;
  img.width = img.height = 8;
  img.channels = 3;
  img.data.assign(8 * 8 * 3, 100);
  const std::string path = (tmp.dir / "small.jpg").string();
  pd::save_image(path, img);
  std::string b = pd::read_file(path);
  *sof = b.find("\xff\xc0");
  return b;
}

// The same JPEG with its frame header declaring width x height.
std::string with_size(std::string b, size_t sof, int width, int height) {
  b[sof + 5] = char(height >> 8);
  b[sof + 6] = char(height & 0xff);
  b[sof + 7] = char(width >> 8);
  b[sof + 8] = char(width & 0xff);
  return b;
}

// What libjpeg passes over between two segments (and the loader's size check used to stop at,
// so that it checked nothing): each is put in front of the frame header.
const std::pair<const char*, std::string> kJunkBeforeTheFrameHeader[] = {
    {"a stray byte", std::string("\x00", 1)},
    {"a stuffed 0xFF 0x00", std::string("\xff\x00", 2)},
    {"an RST0 marker (no length)", std::string("\xff\xd0", 2)},
    {"an APP5 segment of length 0", std::string("\xff\xe5\x00\x00", 4)},
};
#endif

}  // namespace

// An empty float32 array (shape (0,) or (0, 3)) converts to no floats (it used to memcpy from a
// null pointer: undefined behaviour, reported by UBSan).
TEST(IoFuzzFindings, EmptyFloatArrayConvertsToNoFloats) {
  for (const std::string shape : {"(0,)", "(0, 3)"}) {
    pd::NpyArray a = pd::parse_npy(npy_bytes("<f4", shape, ""), "empty.npy");
    EXPECT_EQ(a.numel(), 0) << shape;
    EXPECT_TRUE(a.to_floats().empty()) << shape;
    EXPECT_TRUE(a.to_ints().empty()) << shape;
  }
}

// An array of objects (dtype '<O', kept as raw bytes) declaring 10^11 elements is not converted
// to numbers: a clear error before any allocation (it used to allocate 10^11 floats first).
TEST(IoFuzzFindings, ObjectArrayWithAHugeShapeIsNotConverted) {
  pd::NpyArray a = pd::parse_npy(npy_bytes("<O", "(100000000000,)", "\x80\x02]q\x00."), "objects.npy");
  const std::string e = pd_test::error_of([&] { (void)a.to_floats(); });
  EXPECT_NE(e.find("not a numeric array"), std::string::npos) << e;
  EXPECT_NE(pd_test::error_of([&] { (void)a.to_ints(); }).find("not a numeric array"), std::string::npos);
}

#ifdef PD_TEST_HAVE_IMAGE
// Bytes of a format load_image does not read (here a valid 2x2 PPM, a format OpenCV decodes) are
// refused by their signature before OpenCV's decoders probe them (some took ~0.1 s CPU on a few
// hundred bytes of garbage).
TEST(IoFuzzFindings, ImagesOfOtherFormatsAreRefusedByTheirSignature) {
  const TempDir tmp("pd_fuzz_findings_image");
  const std::string path = (tmp.dir / "photo.png").string();
  pd::write_file_atomic(path, std::string("P6\n2 2\n255\n") + std::string(12, '\x7f'));
  const std::string e = pd_test::error_of([&] { (void)pd::load_image(path); });
  EXPECT_NE(e.find(path + ": not a readable image (expected PNG, JPEG, BMP, TIFF or WebP)"), std::string::npos) << e;
}

// A PNG header declaring 4294967295 x 4294967295 is refused by the pixel limit (its product
// overflowed 64 bits: undefined behaviour, reported by UBSan).
TEST(IoFuzzFindings, PngHeaderOfMaximalSidesIsRefusedWithoutOverflow) {
  const TempDir tmp("pd_fuzz_findings_png");
  const std::string path = (tmp.dir / "huge.png").string();
  std::string b = "\x89PNG\r\n\x1a\n";
  b += std::string("\0\0\0\x0dIHDR", 8) + std::string(8, '\xff') + std::string("\x08\x02\0\0\0", 5);
  pd::write_file_atomic(path, b + std::string(64, '\0'));
  const std::string e = pd_test::error_of([&] { (void)pd::load_image(path); });
  EXPECT_NE(e.find(path + ": image is 4294967295x4294967295 (18446744065120 megapixels), above the limit"),
            std::string::npos)
      << e;
}
// A 600-byte JPEG whose header declares 65304 x 231 (15 megapixels) is refused as cut or corrupt
// before decoding (libjpeg decoded it in full, grey where data is missing: over 1 s under ASan).
TEST(IoFuzzFindings, TinyJpegDeclaringMegapixelsIsRefusedBeforeDecoding) {
  const TempDir tmp("pd_fuzz_findings_jpeg");
  const std::string path = (tmp.dir / "cut.jpg").string();
  // SOI, APP0 (JFIF), SOF0: 8-bit, height 231, width 65304, 3 components; then filler.
  std::string b = "\xff\xd8\xff\xe0";
  b += std::string("\x00\x10JFIF\x00\x01\x01\x00\x00\x01\x00\x01\x00\x00", 16);
  b += std::string("\xff\xc0\x00\x11\x08\x00\xe7\xff\x18\x03\x01\x22\x00\x02\x11\x01\x03\x11\x01", 19);
  b += std::string(600 - b.size(), '\x0a');
  pd::write_file_atomic(path, b);
  const std::string e = pd_test::error_of([&] { (void)pd::load_image(path); });
  EXPECT_NE(e.find(path + ": the JPEG header declares 65304x231 pixels for a file of 600 bytes"), std::string::npos) << e;
}
// The JPEG finding that stayed open: a ~600-byte JPEG whose frame header declares 16 megapixels
// behind a byte sequence libjpeg skips (a stray byte, a stuffed 0xFF 0x00, an RSTn marker, an
// APPn segment of length 0) passed the size check, which stopped at that sequence and so checked
// nothing; libjpeg then decoded all 16 megapixels (grey where data is missing: 7 s in the fuzz
// target under ASan, twice: image and mask). The markers are now walked as libjpeg walks them.
TEST(IoFuzzFindings, JpegSizeIsCheckedBehindBytesLibjpegSkips) {
  const TempDir tmp("pd_fuzz_findings_jpeg_skip");
  size_t sof = 0;
  const std::string jpg = small_jpeg(tmp, &sof);
  ASSERT_NE(sof, std::string::npos);
  for (const auto& [what, junk] : kJunkBeforeTheFrameHeader) {
    const std::string path = (tmp.dir / "skip.jpg").string();
    // The 8x8 image with the junk in front of its frame header still loads (libjpeg skips it) ...
    pd::write_file_atomic(path, jpg.substr(0, sof) + junk + jpg.substr(sof));
    const pd::ImageU8 ok = pd::load_image(path);
    EXPECT_EQ(ok.width, 8) << what;
    EXPECT_EQ(ok.height, 8) << what;
    // ... and declaring 4000x4000 it is refused before decoding.
    const std::string big = with_size(jpg, sof, 4000, 4000);
    const std::string bytes = big.substr(0, sof) + junk + big.substr(sof);
    pd::write_file_atomic(path, bytes);
    const std::string e = pd_test::error_of([&] { (void)pd::load_image(path); });
    EXPECT_NE(e.find(path + ": the JPEG header declares 4000x4000 pixels for a file of " + std::to_string(bytes.size()) +
                     " bytes: truncated or corrupt"),
              std::string::npos)
        << what << ": " << e;
  }
}

// A JPEG where libjpeg finds no frame header before the image data is refused by the loader
// with what it found instead (the size check used to be skipped for them).
TEST(IoFuzzFindings, JpegWithoutAFrameHeaderIsRefusedSayingWhy) {
  const TempDir tmp("pd_fuzz_findings_jpeg_nosof");
  size_t sof = 0;
  const std::string jpg = small_jpeg(tmp, &sof);
  ASSERT_NE(sof, std::string::npos);
  const size_t sos = jpg.find("\xff\xda");
  ASSERT_NE(sos, std::string::npos);
  const std::string path = (tmp.dir / "nosof.jpg").string();
  const std::string expected = path + ": not a readable JPEG (expected a frame header, SOF0/1/2/9/10, before the image data): ";
  const std::pair<std::string, std::string> cases[] = {
      {jpg.substr(0, sof), "the file has none (truncated or corrupt)"},                       // cut before the SOF
      {jpg.substr(0, sof + 6), "the file has none (truncated or corrupt)"},                   // cut inside it
      {jpg.substr(0, sof) + jpg.substr(sos), "image data (a start of scan) comes first"},     // SOF removed
      {jpg.substr(0, sof) + "\xff\xc3" + jpg.substr(sof + 2), "the frame header is SOF3, a JPEG process libjpeg does not decode"},
      {jpg.substr(0, sof) + "\xff\x02" + jpg.substr(sof), "an unknown marker 0xFF02 comes first"},
  };
  for (const auto& [bytes, why] : cases) {
    pd::write_file_atomic(path, bytes);
    const std::string e = pd_test::error_of([&] { (void)pd::load_image(path); });
    EXPECT_NE(e.find(expected + why), std::string::npos) << e;
  }
}

// libjpeg goes over every coefficient of the image once per scan: a JPEG of many tiny scans
// (11 bytes each) costs ~0.3 ms per megapixel per scan (1010 scans of 0.5 megapixels in 11 KB:
// 0.1-0.25 s; the 1000-pixels-per-byte rule lets the area grow with the file, so the time grows
// with its square). More than 100 scans (encoders write about 10) are refused before decoding.
TEST(IoFuzzFindings, JpegOfManyScansIsRefusedBeforeDecoding) {
  const TempDir tmp("pd_fuzz_findings_jpeg_scans");
  size_t sof = 0;
  const std::string jpg = small_jpeg(tmp, &sof);
  const size_t sos = jpg.find("\xff\xda"), eoi = jpg.rfind("\xff\xd9");
  ASSERT_NE(sos, std::string::npos);
  ASSERT_EQ(eoi, jpg.size() - 2);
  const std::string scan = jpg.substr(sos, eoi - sos);  // its header and entropy-coded data
  const std::string path = (tmp.dir / "scans.jpg").string();
  std::string repeated;
  for (int i = 0; i < 101; ++i) repeated += scan;
  pd::write_file_atomic(path, jpg.substr(0, sos) + repeated + "\xff\xd9");
  const std::string e = pd_test::error_of([&] { (void)pd::load_image(path); });
  EXPECT_NE(e.find(path + ": the JPEG has 101 scans, more than the limit of 100"), std::string::npos) << e;
  // The original, one scan, loads.
  pd::write_file_atomic(path, jpg);
  EXPECT_EQ(pd::load_image(path).width, 8);
}
#endif
