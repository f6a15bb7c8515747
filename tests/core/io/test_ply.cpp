// PLY point clouds.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/io/ply.h"
#include "core/util/error.h"
#include "tests/temp_dir.h"

namespace fs = std::filesystem;
using namespace pd;

TEST(Ply, RoundTrip) {
  const TempDir tmp("pd_fit_ply");
  const fs::path& dir = tmp.dir;
  std::vector<float> pts = {0.f, 1.f, 2.f, -1.5f, 0.25f, 3.f};
  write_points_ply((dir / "a.ply").string(), pts, {255, 0, 0, 0, 255, 0});
  EXPECT_EQ(read_points_ply((dir / "a.ply").string()), pts);
  write_points_ply((dir / "b.ply").string(), pts);
  EXPECT_EQ(read_points_ply((dir / "b.ply").string()), pts);
  std::ofstream(dir / "c.ply") << "ply\nformat ascii 1.0\nend_header\n";
  EXPECT_THROW(read_points_ply((dir / "c.ply").string()), Error);
}

TEST(Ply, NormalsAndColoursRoundTripInAnyPropertyOrder) {
  const TempDir tmp("pd_ply_normals");
  const std::string a = (tmp.dir / "a.ply").string();
  PlyCloud c;
  c.points = {0.f, 1.f, 2.f, -1.5f, 0.25f, 3.f};
  c.normals = {0.f, 0.f, 1.f, 0.6f, 0.8f, 0.f};
  c.rgb = {255, 0, 7, 0, 255, 9};
  write_ply(a, c);
  const PlyCloud r = read_ply(a);
  EXPECT_EQ(r.points, c.points);
  EXPECT_EQ(r.normals, c.normals);
  EXPECT_EQ(r.rgb, c.rgb);
  EXPECT_EQ(read_points_ply(a), c.points);
  // Another writer's order (colours before normals, an extra property between) reads the same.
  std::string h = "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                  "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
                  "property float quality\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n";
  const float xyz[3] = {1, 2, 3}, q = 0.5f, n[3] = {0, 1, 0};
  const unsigned char col[3] = {10, 20, 30};
  h.append(reinterpret_cast<const char*>(xyz), 12).append(reinterpret_cast<const char*>(col), 3);
  h.append(reinterpret_cast<const char*>(&q), 4).append(reinterpret_cast<const char*>(n), 12);
  std::ofstream((tmp.dir / "b.ply").string(), std::ios::binary) << h;
  const PlyCloud b = read_ply((tmp.dir / "b.ply").string());
  EXPECT_EQ(b.normals, std::vector<float>({0, 1, 0}));
  EXPECT_EQ(b.rgb, std::vector<uint8_t>({10, 20, 30}));
  // Half a normal is an error naming the file.
  std::ofstream((tmp.dir / "c.ply").string(), std::ios::binary)
      << "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
         "property float z\nproperty float nx\nend_header\n";
  try {
    read_ply((tmp.dir / "c.ply").string());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("c.ply"), std::string::npos);
  }
}
