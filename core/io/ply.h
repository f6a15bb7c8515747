// PLY point clouds: binary little-endian, float x y z [+ float nx ny nz] [+ uchar red green blue]
// per vertex, in that order (metres, the body world frame for the outfit points; normals unit).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace pd {

// A point cloud with optional per-point normals and colours.
struct PlyCloud {
  std::vector<float> points;   // N*3
  std::vector<float> normals;  // empty or N*3 (float nx, ny, nz)
  std::vector<uint8_t> rgb;    // empty or N*3 (uchar red, green, blue)
  size_t size() const { return points.size() / 3; }
};

// points N*3; rgb empty or N*3. Atomic.
void write_points_ply(const std::string& path, const std::vector<float>& points,
                      const std::vector<uint8_t>& rgb = {});
// The same with normals (written as nx ny nz after x y z when not empty). Atomic.
void write_ply(const std::string& path, const PlyCloud& cloud);
// N*3 positions (other properties skipped). pd::Error naming the path for other PLY flavours.
std::vector<float> read_points_ply(const std::string& path);
// Positions plus float nx ny nz and uchar red green blue when the file has them (wherever they
// sit among the vertex properties; a property of another type under those names is an error).
PlyCloud read_ply(const std::string& path);

}  // namespace pd
