// PLY point clouds (see ply.h).
#include "core/io/ply.h"

#include <array>
#include <cmath>
#include <cstring>
#include <sstream>

#include "core/util/error.h"
#include "core/util/files.h"

namespace pd {

void write_points_ply(const std::string& path, const std::vector<float>& points, const std::vector<uint8_t>& rgb) {
  PlyCloud cloud;
  cloud.points = points;
  cloud.rgb = rgb;
  write_ply(path, cloud);
}

void write_ply(const std::string& path, const PlyCloud& cloud) {
  const std::vector<float>& points = cloud.points;
  const size_t n = points.size() / 3;
  if (points.size() != 3 * n) throw_error(path, "PLY points must be N*3");
  const bool color = !cloud.rgb.empty(), normal = !cloud.normals.empty();
  if (color && cloud.rgb.size() != 3 * n) throw_error(path, "PLY colours must be N*3");
  if (normal && cloud.normals.size() != 3 * n) throw_error(path, "PLY normals must be N*3");
  std::string h = "ply\nformat binary_little_endian 1.0\ncomment PointDrape outfit points (metres, body world frame)\n";
  h += "element vertex " + std::to_string(n) + "\nproperty float x\nproperty float y\nproperty float z\n";
  if (normal) h += "property float nx\nproperty float ny\nproperty float nz\n";
  if (color) h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  h += "end_header\n";
  std::string out = h;
  out.reserve(h.size() + n * (12 + (normal ? 12 : 0) + (color ? 3 : 0)));
  for (size_t i = 0; i < n; ++i) {
    out.append(reinterpret_cast<const char*>(&points[3 * i]), 12);
    if (normal) out.append(reinterpret_cast<const char*>(&cloud.normals[3 * i]), 12);
    if (color) out.append(reinterpret_cast<const char*>(&cloud.rgb[3 * i]), 3);
  }
  write_file_atomic(path, out);
}

namespace {
// Bytes of a PLY scalar property type; 0 when unknown.
size_t ply_type_size(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}
}  // namespace

std::vector<float> read_points_ply(const std::string& path) { return read_ply(path).points; }

PlyCloud read_ply(const std::string& path) {
  std::string data = read_file(path);
  size_t end = data.find("end_header\n");
  if (data.rfind("ply\n", 0) != 0 || end == std::string::npos) throw_error(path, "not a PLY file");
  std::istringstream header(data.substr(0, end));
  std::string line;
  bool binary_le = false, in_vertex = false, seen_element = false;
  long long n = -1;
  size_t stride = 0;
  std::vector<std::string> names, types;
  std::vector<size_t> offsets;
  while (std::getline(header, line)) {
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      std::string f;
      ls >> f;
      binary_le = f == "binary_little_endian";
    } else if (word == "element") {
      std::string name, count;
      ls >> name >> count;
      in_vertex = name == "vertex";
      if (in_vertex) {
        if (seen_element) throw_error(path, "the 'vertex' element must come first in the PLY header");
        size_t used = 0;
        try {
          n = std::stoll(count, &used);
        } catch (...) {
          used = 0;
        }
        if (used == 0 || used != count.size() || n < 0)
          throw_error(path, "bad vertex count '" + count + "' (expected a non-negative integer)");
      }
      seen_element = true;
    } else if (word == "property" && in_vertex) {
      std::string type, name;
      ls >> type >> name;
      if (type == "list") throw_error(path, "list properties in the vertex element are not supported");
      const size_t sz = ply_type_size(type);
      if (sz == 0) throw_error(path, "unknown PLY property type '" + type + "'");
      if (names.size() < 3 && type != "float" && type != "float32")
        throw_error(path, "expected float x, y, z as the first vertex properties, got " + type + " " + name);
      names.push_back(name);
      types.push_back(type);
      offsets.push_back(stride);
      stride += sz;
    }
  }
  if (!binary_le) throw_error(path, "only binary little-endian PLY is supported");
  if (n < 0) throw_error(path, "PLY without 'element vertex'");
  if (names.size() < 3 || names[0] != "x" || names[1] != "y" || names[2] != "z")
    throw_error(path, "expected float x, y, z as the first vertex properties");
  const size_t body = end + 11;
  // The declared count is checked against the bytes present before anything is allocated.
  const size_t have = data.size() - body;
  if (static_cast<unsigned long long>(n) > have / stride)
    throw_error(path, "PLY data truncated: " + std::to_string(n) + " vertices of " + std::to_string(stride) +
                          " bytes declared, " + std::to_string(have) + " bytes present");
  // Offsets of the optional normal and colour properties (npos when absent); all three or none.
  auto find_group = [&](const char* const keys[3], bool is_float) {
    std::array<size_t, 3> off{std::string::npos, std::string::npos, std::string::npos};
    int found = 0;
    for (int k = 0; k < 3; ++k)
      for (size_t j = 3; j < names.size(); ++j)
        if (names[j] == keys[k]) {
          const bool ok = is_float ? (types[j] == "float" || types[j] == "float32")
                                   : (types[j] == "uchar" || types[j] == "uint8");
          if (!ok)
            throw_error(path, "vertex property '" + names[j] + "' must be " + (is_float ? "float" : "uchar") +
                                  ", got " + types[j]);
          off[k] = offsets[j];
          ++found;
          break;
        }
    if (found != 0 && found != 3)
      throw_error(path, std::string("vertex properties ") + keys[0] + " " + keys[1] + " " + keys[2] +
                            " must come together");
    return off;
  };
  static const char* const kNormal[3] = {"nx", "ny", "nz"};
  static const char* const kColor[3] = {"red", "green", "blue"};
  const std::array<size_t, 3> noff = find_group(kNormal, true), coff = find_group(kColor, false);
  const bool has_normals = noff[0] != std::string::npos, has_rgb = coff[0] != std::string::npos;
  PlyCloud cloud;
  std::vector<float>& pts = cloud.points;
  pts.resize(3 * static_cast<size_t>(n));
  if (has_normals) cloud.normals.resize(pts.size());
  if (has_rgb) cloud.rgb.resize(pts.size());
  for (size_t i = 0; i < static_cast<size_t>(n); ++i) {
    const char* row = data.data() + body + i * stride;
    std::memcpy(&pts[3 * i], row, 12);
    for (int k = 0; k < 3; ++k) {
      if (has_normals) std::memcpy(&cloud.normals[3 * i + k], row + noff[k], 4);
      if (has_rgb) cloud.rgb[3 * i + k] = static_cast<uint8_t>(row[coff[k]]);
    }
  }
  for (size_t i = 0; i < pts.size(); ++i)
    if (!std::isfinite(pts[i]))
      throw_error(path, "vertex " + std::to_string(i / 3) + " has a NaN or infinite coordinate");
  for (size_t i = 0; i < cloud.normals.size(); ++i)
    if (!std::isfinite(cloud.normals[i]))
      throw_error(path, "vertex " + std::to_string(i / 3) + " has a NaN or infinite normal");
  return cloud;
}

}  // namespace pd
