// Images and masks from hostile files: zero-size, directories, empty files, oversized
// headers, opaque RGBA / grey+alpha masks, 16-bit 0/1 masks, masks covering everything.
// Built into test_core_io when the image library (OpenCV) is (PD_TEST_HAVE_IMAGE).
#ifdef PD_TEST_HAVE_IMAGE
#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <filesystem>
#include <fstream>

#include "core/io/image.h"
#include "core/io/mask.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/log.h"
#include "tests/test_util.h"

using pd_test::error_of;
#include "tests/temp_dir.h"

namespace fs = std::filesystem;
using namespace pd;

namespace {

void be32(std::string& b, uint32_t v) {
  for (int k = 3; k >= 0; --k) b.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}

// Test fixture only: a PNG of a colour type / bit depth save_image does not write (grey+alpha,
// 16-bit grey). `rows` holds the raw scanline bytes (big-endian samples, no filter byte).
std::string fixture_png(int w, int h, int bit_depth, int colour_type, const std::string& rows) {
  auto chunk = [](std::string& out, const char* type, const std::string& data) {
    be32(out, static_cast<uint32_t>(data.size()));
    std::string td = std::string(type, 4) + data;
    out += td;
    be32(out, static_cast<uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(td.data()), static_cast<uInt>(td.size()))));
  };
  std::string ihdr;
  be32(ihdr, static_cast<uint32_t>(w));
  be32(ihdr, static_cast<uint32_t>(h));
  ihdr += {static_cast<char>(bit_depth), static_cast<char>(colour_type), 0, 0, 0};
  const size_t stride = h > 0 ? rows.size() / h : 0;
  std::string raw;
  for (int y = 0; y < h; ++y) raw += '\0' + rows.substr(y * stride, stride);
  uLongf zlen = compressBound(static_cast<uLong>(raw.size()));
  std::string z(zlen, '\0');
  compress(reinterpret_cast<Bytef*>(z.data()), &zlen, reinterpret_cast<const Bytef*>(raw.data()),
           static_cast<uLong>(raw.size()));
  z.resize(zlen);
  std::string out = "\x89PNG\r\n\x1a\n";
  chunk(out, "IHDR", ihdr);
  chunk(out, "IDAT", z);
  chunk(out, "IEND", "");
  return out;
}

void write_bytes(const std::string& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }

ImageU8 blank(int w, int h, int c, uint8_t v = 0) {
  ImageU8 im;
  im.width = w;
  im.height = h;
  im.channels = c;
  im.data.assign(size_t(w) * h * c, v);
  return im;
}

// 10x10, cloth = the left 4 columns.
bool truth(int x, int) { return x < 4; }

}  // namespace

TEST(ImageRobust, EmptyDirectoryZeroSizeAndOversizedImagesAreClearErrors) {
  const std::string dir = process_temp_dir("pd_image_robust_img");
  write_bytes(dir + "/empty.png", "");
  std::string e = error_of([&] { load_image(dir + "/empty.png"); });
  EXPECT_NE(e.find("empty.png"), std::string::npos) << e;
  EXPECT_NE(e.find("empty (0 bytes)"), std::string::npos) << e;
  EXPECT_EQ(e.find("Assertion"), std::string::npos) << e;
  fs::create_directories(dir + "/photo.png");
  e = error_of([&] { load_image(dir + "/photo.png"); });
  EXPECT_NE(e.find("is a directory"), std::string::npos) << e;
  EXPECT_NE(error_of([&] { load_cloth_mask(dir + "/photo.png"); }).find("is a directory"), std::string::npos);
  // A PNG whose header says 0 x 10.
  std::string png = fixture_png(1, 10, 8, 0, std::string(10, '\x80'));
  std::string zero = png;
  zero[16] = zero[17] = zero[18] = zero[19] = 0;
  write_bytes(dir + "/zero.png", zero);
  e = error_of([&] { load_image(dir + "/zero.png"); });
  EXPECT_NE(e.find("zero-size"), std::string::npos) << e;
  // A header declaring 40000 x 40000 (1.6 gigapixels): refused from the header, before decoding.
  std::string big = png;
  big[16] = big[20] = 0;
  big[17] = big[21] = 0;
  big[18] = big[22] = static_cast<char>(40000 >> 8);
  big[19] = big[23] = static_cast<char>(40000 & 0xff);
  write_bytes(dir + "/big.png", big);
  e = error_of([&] { load_image(dir + "/big.png"); });
  EXPECT_NE(e.find("40000x40000"), std::string::npos) << e;
  EXPECT_NE(e.find("limit of 100 megapixels"), std::string::npos) << e;
  // The same for a JPEG (its SOF marker).
  save_image(dir + "/small.jpg", blank(8, 8, 3, 100));
  std::string jpg = read_file(dir + "/small.jpg");
  size_t sof = jpg.find("\xff\xc0");
  ASSERT_NE(sof, std::string::npos);
  jpg[sof + 5] = jpg[sof + 7] = static_cast<char>(0xc3);  // 50000 x 50000 (0xc350)
  jpg[sof + 6] = jpg[sof + 8] = static_cast<char>(0x50);
  write_bytes(dir + "/big.jpg", jpg);
  e = error_of([&] { load_image(dir + "/big.jpg"); });
  EXPECT_NE(e.find("50000x50000"), std::string::npos) << e;
  // The unmodified files load.
  write_bytes(dir + "/ok.png", png);
  EXPECT_EQ(load_image(dir + "/ok.png", true).height, 10);
  EXPECT_EQ(load_image(dir + "/small.jpg").width, 8);
}

TEST(ImageRobust, OpaqueRgbaAndGreyAlphaMasksAreNotInverted) {
  const std::string dir = process_temp_dir("pd_image_robust_mask");
  // Opaque RGBA: white cloth on black, alpha 255 everywhere (was read as alpha - red: inverted).
  ImageU8 rgba = blank(10, 10, 4);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) {
      for (int c = 0; c < 3; ++c) rgba.at(x, y, c) = truth(x, y) ? 255 : 0;
      rgba.at(x, y, 3) = 255;
    }
  save_image(dir + "/opaque.png", rgba);
  Mask m = load_cloth_mask(dir + "/opaque.png");
  EXPECT_EQ(m.count(), 40u);
  EXPECT_EQ(m.at(0, 0), 1);
  EXPECT_EQ(m.at(9, 9), 0);
  // Grey+alpha (PNG colour type 4), opaque.
  std::string rows;
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) rows += {static_cast<char>(truth(x, y) ? 255 : 0), static_cast<char>(255)};
  write_bytes(dir + "/ga.png", fixture_png(10, 10, 8, 4, rows));
  m = load_cloth_mask(dir + "/ga.png");
  EXPECT_EQ(m.count(), 40u);
  EXPECT_EQ(m.at(1, 5), 1);
  // Grey+alpha with the cloth white and the rest transparent: the grey where opaque.
  rows.clear();
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x)
      rows += {static_cast<char>(truth(x, y) ? 255 : 0), static_cast<char>(truth(x, y) ? 255 : 0)};
  write_bytes(dir + "/ga2.png", fixture_png(10, 10, 8, 4, rows));
  EXPECT_EQ(load_cloth_mask(dir + "/ga2.png").count(), 40u);
  // The mask in the alpha channel over a constant colour.
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) {
      for (int c = 0; c < 3; ++c) rgba.at(x, y, c) = 0;
      rgba.at(x, y, 3) = truth(x, y) ? 255 : 0;
    }
  save_image(dir + "/alpha.png", rgba);
  EXPECT_EQ(load_cloth_mask(dir + "/alpha.png").count(), 40u);
  // The paper's samples (alpha and colour both vary) are still alpha minus red.
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) {
      rgba.at(x, y, 0) = x < 2 ? 255 : 0;  // red = non-cloth body
      rgba.at(x, y, 3) = y < 9 ? 255 : 0;  // background row
    }
  save_image(dir + "/paper.png", rgba);
  EXPECT_EQ(load_cloth_mask(dir + "/paper.png").count(), size_t(8 * 9));
}

TEST(ImageRobust, SixteenBitZeroOneMaskIsReadAsAMask) {
  const std::string dir = process_temp_dir("pd_image_robust_m16");
  std::string rows;
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) rows += {0, static_cast<char>(truth(x, y) ? 1 : 0)};  // big-endian 16-bit 0/1
  write_bytes(dir + "/m16.png", fixture_png(10, 10, 16, 0, rows));
  Mask m = load_cloth_mask(dir + "/m16.png");  // was "the mask is empty"
  EXPECT_EQ(m.count(), 40u);
  // A 16-bit photo-range image is still scaled to 8 bits.
  rows.clear();
  for (int i = 0; i < 100; ++i) rows += {static_cast<char>(0xff), static_cast<char>(0xff)};
  write_bytes(dir + "/p16.png", fixture_png(10, 10, 16, 0, rows));
  EXPECT_EQ(load_image(dir + "/p16.png", true).at(0, 0), 255);
}

TEST(ImageRobust, MaskCoveringEveryPixelWarns) {
  const std::string dir = process_temp_dir("pd_image_robust_white");
  save_image(dir + "/white.png", blank(10, 10, 1, 255));
  std::vector<std::string> warnings;
  set_log_sink([&](LogLevel level, const std::string& text) {
    if (level == LogLevel::Warning) warnings.push_back(text);
  });
  Mask m = load_cloth_mask(dir + "/white.png");
  ImageU8 half = blank(10, 10, 1, 0);
  for (int x = 0; x < 5; ++x) half.at(x, 0) = 255;
  save_image(dir + "/half.png", half);
  load_cloth_mask(dir + "/half.png");
  set_log_sink(nullptr);
  EXPECT_EQ(m.count(), 100u);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("white.png"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("whole image"), std::string::npos) << warnings[0];
}
#endif  // PD_TEST_HAVE_IMAGE
