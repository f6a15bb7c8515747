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
