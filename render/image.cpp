#include "render/image.h"

#include "core/io/image.h"
#include "core/util/error.h"

namespace pd::render {

void save_png(const RgbaImage& image, const std::string& path, bool keep_alpha) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgba.size() != static_cast<size_t>(image.width) * image.height * 4)
    throw_error(path, "cannot save an empty or malformed image");
  ImageU8 out;
  out.width = image.width;
  out.height = image.height;
  out.channels = keep_alpha ? 4 : 3;
  if (keep_alpha) {
    out.data = image.rgba;
  } else {
    out.data.resize(static_cast<size_t>(image.width) * image.height * 3);
    for (size_t i = 0, n = out.data.size() / 3; i < n; ++i)
      for (int c = 0; c < 3; ++c) out.data[i * 3 + c] = image.rgba[i * 4 + c];
  }
  save_image(path, out);  // core/io: PNG by extension, atomic
}

RgbaImage load_image(const std::string& path) {
  const ImageU8 in = pd::load_image(path, /*keep_channels=*/true);  // pd::Error naming the path
  RgbaImage img;
  img.width = in.width;
  img.height = in.height;
  img.rgba.assign(static_cast<size_t>(in.width) * in.height * 4, 255);
  const int n = in.channels;
  for (size_t i = 0, count = img.rgba.size() / 4; i < count; ++i) {
    const uint8_t* p = &in.data[i * n];
    uint8_t* q = &img.rgba[i * 4];
    if (n >= 3) {
      for (int c = 0; c < 3; ++c) q[c] = p[c];
    } else {
      q[0] = q[1] = q[2] = p[0];  // grey
    }
    if (n == 4) q[3] = p[3];
    if (n == 2) q[3] = p[1];
  }
  return img;
}

}  // namespace pd::render
