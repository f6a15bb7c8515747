// Normals, mean spacing, the Poisson mesh and its density trim on shapes whose answer is known.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <torch/torch.h>

#include "core/drape/losses.h"
#include "core/export/outfit_mesh.h"
#include "core/export/point_normals.h"
#include "tests/test_util.h"

namespace {

// n points uniform on the sphere of radius r about c (seeded); only y >= min_y kept.
std::vector<float> sphere_points(int n, float r, const float c[3], float min_y = -1e9f, uint32_t seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g;
  std::vector<float> p;
  while (int(p.size() / 3) < n) {
    float v[3] = {g(rng), g(rng), g(rng)};
    const float len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (len < 1e-6f || v[1] / len * r < min_y) continue;
    for (int d = 0; d < 3; ++d) p.push_back(c[d] + r * v[d] / len);
  }
  return p;
}

double chamfer(const std::vector<float>& a, const std::vector<float>& b) {
  return pd::chamfer_squared(torch::tensor(a).view({1, -1, 3}), torch::tensor(b).view({1, -1, 3})).item<double>();
}

const float kCentre[3] = {0.1f, 1.0f, -0.2f};

}  // namespace

TEST(ExportNormals, SphereNormalsAreRadialAndOutward) {
  const float r = 0.3f;
  const auto p = sphere_points(3000, r, kCentre);
  const auto n = pd::estimate_normals(p, 12);
  double worst = 1.0;
  for (size_t i = 0; i < p.size() / 3; ++i) {
    double dot = 0, len = 0;
    for (int d = 0; d < 3; ++d) {
      dot += n[3 * i + d] * (p[3 * i + d] - kCentre[d]) / r;
      len += n[3 * i + d] * n[3 * i + d];
    }
    EXPECT_NEAR(len, 1.0, 1e-5);
    worst = std::min(worst, dot);
  }
  EXPECT_GT(worst, 0.95);  // radial and pointing out, not in
  // Orientation follows `outward`: asking for inward flips every normal.
  std::vector<float> inward(p.size());
  for (size_t i = 0; i < p.size(); ++i) inward[i] = kCentre[i % 3] - p[i];
  const auto m = pd::estimate_normals(p, 12, inward);
  for (size_t i = 0; i < p.size(); ++i) EXPECT_NEAR(m[i], -n[i], 1e-5);
}

TEST(ExportNormals, MeanSpacingOfAGrid) {
  std::vector<float> grid;
  for (int x = 0; x < 20; ++x)
    for (int z = 0; z < 20; ++z) grid.insert(grid.end(), {x * 0.01f, 0.5f, z * 0.01f});
  // 4 neighbours at 1 cm for an interior point: the mean over k=4 is 1 cm inside, a bit more at the edges.
  const double s = pd::mean_spacing(grid, 4);
  EXPECT_GT(s, 0.0099);
  EXPECT_LT(s, 0.0110);
}

TEST(ExportMesh, PoissonOfASphereLiesOnTheSphere) {
  if (!pd::poisson_available()) GTEST_SKIP() << "built without CGAL (packaging/setup-deps.sh installs libcgal-dev)";
  const float r = 0.25f;
  const auto p = sphere_points(2000, r, kCentre);
  pd::TriMesh mesh = pd::reconstruct_outfit_mesh(p, {});
  ASSERT_GT(mesh.num_faces(), 200);
  double worst = 0;
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    double d2 = 0;
    for (int d = 0; d < 3; ++d) d2 += std::pow(mesh.vertices[3 * v + d] - kCentre[d], 2);
    worst = std::max(worst, std::abs(std::sqrt(d2) - r));
  }
  EXPECT_LT(worst, 0.01);  // every vertex within 1 cm of the 25 cm sphere
  // The mesh samples the sphere about as well as the points do: Chamfer to fresh sphere samples.
  // The ratio varies from run to run with CGAL's meshing (3.06x in one clean-clone CI run, below 3x
  // in the others), so the bound is 4x; the 1 cm bound above is the tight one.
  const auto truth = sphere_points(2000, r, kCentre, -1e9f, 7);
  const double mesh_ch = chamfer(mesh.vertices, truth), points_ch = chamfer(p, truth);
  EXPECT_LT(mesh_ch, 4 * points_ch + 1e-5) << mesh_ch << " vs " << points_ch;
  for (int32_t f : mesh.faces) ASSERT_LT(f, mesh.num_vertices());
}

TEST(ExportMesh, DensityTrimDropsTheSurfaceWithoutPoints) {
  // A unit square of two triangles near the points and one far triangle.
  pd::TriMesh m;
  m.vertices = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 5, 5, 5, 6, 5, 5, 5, 6, 5};
  m.faces = {0, 1, 2, 0, 2, 3, 4, 5, 6};
  const std::vector<float> pts = {0.5f, 0.5f, 0.0f, 0.2f, 0.8f, 0.0f, 0.8f, 0.2f, 0.0f};
  pd::TriMesh t = pd::trim_far_triangles(m, pts, 0.5);
  EXPECT_EQ(t.num_faces(), 2);
  EXPECT_EQ(t.num_vertices(), 4);  // the far triangle's vertices go with it
  for (int32_t f : t.faces) EXPECT_LT(f, 4);
  EXPECT_EQ(pd::trim_far_triangles(m, pts, 100.0).num_faces(), 3);

  if (!pd::poisson_available()) GTEST_SKIP() << "built without CGAL";
  // A hemisphere cap (y >= centre): Poisson closes it; the trim removes the closing surface.
  const float r = 0.25f;
  const auto cap = sphere_points(1500, r, kCentre, 0.0f);
  pd::OutfitMeshOptions keep_all;
  keep_all.trim_spacings = 1e6;
  const pd::TriMesh closed = pd::reconstruct_outfit_mesh(cap, {}, keep_all);
  const pd::TriMesh trimmed = pd::reconstruct_outfit_mesh(cap, {});
  auto lowest = [&](const pd::TriMesh& mm) {
    float lo = 1e9f;
    for (int v = 0; v < mm.num_vertices(); ++v) lo = std::min(lo, mm.vertices[3 * v + 1]);
    return lo;
  };
  EXPECT_LT(lowest(closed), kCentre[1] - 0.1f);   // surface well below the cap's rim
  EXPECT_GT(lowest(trimmed), kCentre[1] - 0.08f);  // only what the points support (trim + a triangle)
  EXPECT_LT(trimmed.num_faces(), closed.num_faces());
  EXPECT_GT(trimmed.num_faces(), closed.num_faces() / 5);
}
