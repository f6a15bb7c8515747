#include "render/image.h"

#include <stb_image.h>
#include <stb_image_write.h>

#include "core/util/error.h"
#include "core/util/files.h"

namespace pd::render {

namespace {
void append_bytes(void* context, void* data, int size) {
  static_cast<std::string*>(context)->append(static_cast<const char*>(data), static_cast<size_t>(size));
}
}  // namespace

void save_png(const RgbaImage& image, const std::string& path, bool keep_alpha) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgba.size() != static_cast<size_t>(image.width) * image.height * 4)
    throw_error(path, "cannot save an empty or malformed image");
  std::string bytes;
  int ok = 0;
  if (keep_alpha) {
    ok = stbi_write_png_to_func(append_bytes, &bytes, image.width, image.height, 4, image.rgba.data(),
                                image.width * 4);
  } else {
    std::vector<uint8_t> rgb(static_cast<size_t>(image.width) * image.height * 3);
    for (size_t i = 0, n = rgb.size() / 3; i < n; ++i)
      for (int c = 0; c < 3; ++c) rgb[i * 3 + c] = image.rgba[i * 4 + c];
    ok = stbi_write_png_to_func(append_bytes, &bytes, image.width, image.height, 3, rgb.data(), image.width * 3);
  }
  if (!ok) throw_error(path, "PNG encoding failed");
  write_file_atomic(path, bytes);
}

RgbaImage load_image(const std::string& path) {
  std::string bytes = read_file(path);
  int w = 0, h = 0, n = 0;
  unsigned char* data = stbi_load_from_memory(reinterpret_cast<const unsigned char*>(bytes.data()),
                                              static_cast<int>(bytes.size()), &w, &h, &n, 4);
  if (!data) throw_error(path, std::string("not a readable PNG/JPEG image: ") + stbi_failure_reason());
  RgbaImage img;
  img.width = w;
  img.height = h;
  img.rgba.assign(data, data + static_cast<size_t>(w) * h * 4);
  stbi_image_free(data);
  return img;
}

}  // namespace pd::render
