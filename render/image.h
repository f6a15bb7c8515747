// 8-bit RGBA images on the render side (read-backs, screenshots, backdrops) and their PNG
// I/O through core/io (OpenCV; core/io/image.h).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace pd::render {

struct RgbaImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;  // width*height*4, rows top to bottom
  const uint8_t* at(int x, int y) const { return &rgba[(static_cast<size_t>(y) * width + x) * 4]; }
  uint8_t* at(int x, int y) { return &rgba[(static_cast<size_t>(y) * width + x) * 4]; }
};

// Writes a PNG atomically (RGB when `keep_alpha` is false). Throws pd::Error naming the path.
void save_png(const RgbaImage& image, const std::string& path, bool keep_alpha = false);
// Reads PNG/JPEG into RGBA. Throws pd::Error naming the path.
RgbaImage load_image(const std::string& path);

}  // namespace pd::render
