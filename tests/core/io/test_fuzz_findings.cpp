// Inputs the fuzzers (tests/fuzz) found mishandled by the I/O loaders, each rebuilt here; the
// sanitizer build (POINTDRAPE_SANITIZE) is what turns the undefined-behaviour ones into failures.
#include <gtest/gtest.h>

#include <string>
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
#endif
