// The sampling floor and the distance between two garment datasets.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "core/eval/dataset_distance.h"
#include "core/garment/dataset_io.h"
#include "core/garment/garment_mesh.h"
#include "core/util/error.h"
#include "tests/temp_dir.h"

namespace fs = std::filesystem;

namespace {
// A one-outfit dataset in `dir`: a flat 1 m x 1 m "skirt" sheet with 3 pose samples, the sheet's
// z = `z_step` x sample, sample s's pose[5] = pose[s], its stored points shifted by `point_shift`
// along z from sample 1 on, or its vertices by `vertex_shift` (before sampling, with seed
// point_seed + sample).
void write_sheet_dataset(const std::string& dir, float z_step, const std::array<float, 3>& pose,
                         float point_shift = 0, float vertex_shift = 0, uint64_t point_seed = 100) {
  fs::create_directories(dir);
  pd::OutfitData o;
  o.id = "00000";
  o.garment_class = "skirt";
  o.rest.vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  o.rest.faces = {0, 1, 2, 1, 3, 2};
  o.pieces = {{"skirt", 0, 4}};
  for (int s = 0; s < 3; ++s) {
    pd::PoseSampleData d;
    d.vertices = o.rest.vertices;
    for (size_t i = 2; i < d.vertices.size(); i += 3) d.vertices[i] = z_step * s + (s > 0 ? vertex_shift : 0.f);
    d.pose[5] = pose[s];
    d.points = pd::sample_surface(d.vertices, o.rest.faces, pd::kDatasetPoints, point_seed + s);
    if (s > 0)
      for (size_t i = 2; i < d.points.size(); i += 3) d.points[i] += point_shift;
    o.samples.push_back(d);
  }
  pd::write_outfit(dir, o);
  pd::DatasetInfo info;
  info.split = "holdout";
  info.outfit_ids = {o.id};
  pd::write_dataset_info(dir, info);
}
}  // namespace

// The metric's floor: the sheet sampled twice with 8192 points. For uniform samples of density n
// the mean squared nearest distance is A / (pi n) each way (plus a little from the edges), so both
// directions give about 2 / (pi 8192) = 7.8e-5 m^2; the fitting poses are skipped.
TEST(DatasetDistance, SamplingFloorIsTheScoreOfTheTrueSurfaceResampled) {
  const std::string dir = (fs::temp_directory_path() / ("pd_floor_" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  write_sheet_dataset(dir, 0.3f, {0, 0, 0});  // moved along z per pose
  const pd::SamplingFloor f = pd::sampling_floor(dir, 1);
  EXPECT_EQ(f.samples, 2);
  const double expected = 2.0 / (M_PI * pd::kDatasetPoints);
  EXPECT_GT(f.chamfer_m2, 0.8 * expected);
  EXPECT_LT(f.chamfer_m2, 1.5 * expected);
  ASSERT_EQ(f.per_class.count("skirt"), 1u);
  EXPECT_DOUBLE_EQ(f.per_class.at("skirt"), f.chamfer_m2);
  EXPECT_EQ(pd::sampling_floor(dir, 3).samples, 0);  // every pose is a fitting pose
  fs::remove_all(dir);
}

// Two datasets with the same outfit and poses: the sheet, its points moved along the normal by
// 1 cm in the second set from the second pose on. Every nearest distance is then 1 cm each way
// (2e-4 m^2 for both directions); the first pose is the same in both (0).
TEST(DatasetDistance, ComparesMatchingSamples) {
  const TempDir tmp("pd_ddist");
  const std::string root = tmp.dir.string();
  const std::string a = root + "/a", b = root + "/b", c = root + "/c";
  write_sheet_dataset(a, 0, {0, 0.1f, 0.2f});
  write_sheet_dataset(b, 0, {0, 0.1f, 0.2f}, 0.01f);
  write_sheet_dataset(c, 0, {0, 0.7f, 0.2f});
  EXPECT_NEAR(pd::dataset_distance(a, a, 0).chamfer_m2, 0, 1e-7);
  const pd::SamplingFloor d = pd::dataset_distance(a, b, 0);
  EXPECT_EQ(d.samples, 3);
  EXPECT_NEAR(d.chamfer_m2, 2 * 2e-4 / 3, 3e-6);
  EXPECT_NEAR(pd::dataset_distance(a, b, 1).chamfer_m2, 2e-4, 3e-6);
  EXPECT_NEAR(d.per_class.at("skirt"), d.chamfer_m2, 1e-12);
  EXPECT_THROW(pd::dataset_distance(a, c, 0), pd::Error);  // another pose in sample 1
}

// The same sheet with its points sampled with other seeds: the stored points differ by about the
// sampling floor, the same sites on both drapes not at all; the sheet's vertices moved 1 cm along
// its normal from the second pose on: exactly 1 cm each way at the same sites (2e-4 m^2).
TEST(DatasetDistance, AtTheSameSitesSeesOnlyTheDrape) {
  const TempDir tmp("pd_dsites");
  const std::string root = tmp.dir.string();
  const std::string a = root + "/a", b = root + "/b", c = root + "/c", d = root + "/d";
  write_sheet_dataset(a, 0, {0, 0.1f, 0.2f});
  write_sheet_dataset(b, 0, {0, 0.1f, 0.2f}, 0, 0, 900);
  write_sheet_dataset(c, 0, {0, 0.1f, 0.2f}, 0, 0.01f);
  const double floor = 2.0 / (M_PI * pd::kDatasetPoints);
  EXPECT_GT(pd::dataset_distance(a, b, 0).chamfer_m2, 0.5 * floor);
  const pd::SamplingFloor same = pd::dataset_distance(a, b, 0, 0, true);
  EXPECT_EQ(same.samples, 3);
  EXPECT_EQ(same.chamfer_m2, 0.0);
  EXPECT_NEAR(pd::dataset_distance(a, c, 1, 0, true).chamfer_m2, 2e-4, 1e-7);
  EXPECT_NEAR(pd::dataset_distance(a, c, 0, 0, true).per_class.at("skirt"), 2 * 2e-4 / 3, 1e-7);
  EXPECT_EQ(same.skipped_other_mesh, 0);
  // Another garment mesh (the sheet's diagonal flipped): no corresponding sites, so its samples are
  // left out and counted; the stored points still compare.
  write_sheet_dataset(d, 0, {0, 0.1f, 0.2f});
  pd::OutfitData od = pd::read_outfit(d, "00000", true, true);
  od.rest.faces = {0, 1, 3, 0, 3, 2};
  pd::write_outfit(d, od);
  const pd::SamplingFloor other = pd::dataset_distance(a, d, 0, 0, true);
  EXPECT_EQ(other.samples, 0);
  EXPECT_EQ(other.skipped_other_mesh, 3);
  EXPECT_EQ(pd::dataset_distance(a, d, 0).samples, 3);
}
