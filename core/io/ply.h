// PLY point clouds: binary little-endian, float x y z [+ uchar red green blue] per vertex
// (metres, the body world frame for the outfit points).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace pd {

// points N*3; rgb empty or N*3. Atomic.
void write_points_ply(const std::string& path, const std::vector<float>& points,
                      const std::vector<uint8_t>& rgb = {});
// N*3 positions (colours skipped). pd::Error naming the path for other PLY flavours.
std::vector<float> read_points_ply(const std::string& path);

}  // namespace pd
