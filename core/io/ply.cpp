// PLY point clouds (see ply.h).
#include "core/io/ply.h"

#include <cstring>

#include "core/util/error.h"
#include "core/util/files.h"

namespace pd {

void write_points_ply(const std::string& path, const std::vector<float>& points, const std::vector<uint8_t>& rgb) {
  const size_t n = points.size() / 3;
  bool color = !rgb.empty();
  if (color && rgb.size() != 3 * n) throw_error(path, "PLY colours must be N*3");
  std::string h = "ply\nformat binary_little_endian 1.0\ncomment PointDrape outfit points (metres, body world frame)\n";
  h += "element vertex " + std::to_string(n) + "\nproperty float x\nproperty float y\nproperty float z\n";
  if (color) h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  h += "end_header\n";
  std::string out = h;
  out.reserve(h.size() + n * (12 + (color ? 3 : 0)));
  for (size_t i = 0; i < n; ++i) {
    out.append(reinterpret_cast<const char*>(&points[3 * i]), 12);
    if (color) out.append(reinterpret_cast<const char*>(&rgb[3 * i]), 3);
  }
  write_file_atomic(path, out);
}

std::vector<float> read_points_ply(const std::string& path) {
  std::string data = read_file(path);
  size_t end = data.find("end_header\n");
  if (data.rfind("ply\n", 0) != 0 || end == std::string::npos) throw_error(path, "not a PLY file");
  std::string header = data.substr(0, end);
  if (header.find("format binary_little_endian") == std::string::npos)
    throw_error(path, "only binary little-endian PLY is supported");
  size_t pos = header.find("element vertex ");
  if (pos == std::string::npos) throw_error(path, "PLY without 'element vertex'");
  size_t n = std::stoul(header.substr(pos + 15));
  size_t stride = 12;
  // Count properties after the vertex element: x y z floats first, optional uchar colours.
  if (header.find("property uchar red") != std::string::npos) stride += 3;
  size_t body = end + 11;
  if (data.size() < body + n * stride) throw_error(path, "PLY data truncated");
  std::vector<float> pts(3 * n);
  for (size_t i = 0; i < n; ++i) std::memcpy(&pts[3 * i], data.data() + body + i * stride, 12);
  return pts;
}

}  // namespace pd
