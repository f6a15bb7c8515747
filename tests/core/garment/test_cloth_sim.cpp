// XPBD cloth: pinned square, energy, collisions against analytic meshes.
#include <gtest/gtest.h>

#include <cmath>

#include "core/garment/cloth_sim.h"
#include "core/garment/mesh_collider.h"

using namespace pd;

namespace {

// n x n grid of side `size` in the XY plane at z = 0, top edge at y = 0.
TriMesh square_cloth(int n, float size) {
  TriMesh m;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) m.vertices.insert(m.vertices.end(), {size * i / (n - 1) - size / 2, -size * j / (n - 1), 0.f});
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      int a = j * n + i, b = a + 1, c = a + n, d = c + 1;
      m.faces.insert(m.faces.end(), {a, c, b, b, c, d});
    }
  return m;
}

// UV sphere (closed, outward faces).
TriMesh sphere(float r, int rings, int segs, float cy) {
  TriMesh m;
  m.vertices.insert(m.vertices.end(), {0, cy + r, 0});
  for (int i = 1; i < rings; ++i) {
    float th = static_cast<float>(M_PI) * i / rings;
    for (int j = 0; j < segs; ++j) {
      float ph = 2 * static_cast<float>(M_PI) * j / segs;
      m.vertices.insert(m.vertices.end(), {r * std::sin(th) * std::cos(ph), cy + r * std::cos(th), r * std::sin(th) * std::sin(ph)});
    }
  }
  m.vertices.insert(m.vertices.end(), {0, cy - r, 0});
  const int last = m.num_vertices() - 1;
  for (int j = 0; j < segs; ++j) m.faces.insert(m.faces.end(), {0, 1 + (j + 1) % segs, 1 + j});
  for (int i = 0; i + 2 < rings; ++i)
    for (int j = 0; j < segs; ++j) {
      int a = 1 + i * segs + j, b = 1 + i * segs + (j + 1) % segs, c = a + segs, d = b + segs;
      m.faces.insert(m.faces.end(), {a, b, c, b, d, c});
    }
  for (int j = 0; j < segs; ++j) {
    int base = 1 + (rings - 2) * segs;
    m.faces.insert(m.faces.end(), {last, base + j, base + (j + 1) % segs});
  }
  return m;
}

}  // namespace

TEST(ClothSim, PinnedSquareSettlesWithoutOverStretch) {
  TriMesh cloth = square_cloth(31, 0.6f);
  ClothParams p;
  p.damping = 4.0f;
  ClothSim sim(cloth, p);
  sim.pin(0);
  sim.pin(30);
  for (int f = 0; f < 180; ++f) sim.step();
  EXPECT_LT(sim.kinetic_energy(), 0.05);  // J; the 0.07 kg sheet still sways a little
  sim.relax(60);  // as every dataset sample ends
  // Hanging from its two top corners (0.6 m apart, the inextensible top edge
  // is 0.6 m long, so it stays straight): the free bottom corner hangs below,
  // edges stay near their rest length.
  const auto& x = sim.positions();
  EXPECT_LT(x[3 * (31 * 31 - 1) + 1], -0.55f);
  EXPECT_LT(sim.max_stretch(), 0.10f);
  EXPECT_FLOAT_EQ(x[0], -0.3f);  // pinned corner did not move
  for (float v : x) ASSERT_TRUE(std::isfinite(v));
}

TEST(ClothSim, EnergyDoesNotBlowUp) {
  TriMesh cloth = square_cloth(25, 0.5f);
  ClothParams p;
  ClothSim sim(cloth, p);
  sim.pin(0);
  double e0 = sim.potential_energy() + sim.kinetic_energy();
  double max_total = -1e30;
  for (int f = 0; f < 240; ++f) {
    sim.step();
    max_total = std::max(max_total, sim.potential_energy() + sim.kinetic_energy());
  }
  // A damped system released from rest never gains energy beyond its start.
  EXPECT_LE(max_total, e0 + 1e-6);
  EXPECT_LT(sim.kinetic_energy(), 0.05);
}

TEST(MeshCollider, SignedDistanceToSphere) {
  TriMesh s = sphere(0.2f, 24, 48, 0.f);
  MeshCollider col;
  col.build(s.vertices.data(), s.num_vertices(), s.faces, 0.05f);
  SurfaceHit hit;
  float out[3] = {0.22f, 0.f, 0.f}, in[3] = {0.f, 0.17f, 0.f}, far[3] = {0.5f, 0, 0};
  ASSERT_TRUE(col.closest(out, hit));
  EXPECT_NEAR(hit.signed_dist, 0.02f, 0.003f);
  EXPECT_GT(hit.normal[0], 0.9f);
  ASSERT_TRUE(col.closest(in, hit));
  EXPECT_NEAR(hit.signed_dist, -0.03f, 0.003f);
  EXPECT_GT(hit.normal[1], 0.9f);  // pushes out along +Y
  EXPECT_FALSE(col.closest(far, hit));
}

TEST(ClothSim, ClothDropsOntoSphereAndStaysOutside) {
  TriMesh cloth = square_cloth(31, 0.8f);
  for (int i = 0; i < cloth.num_vertices(); ++i) {
    float y = cloth.vertices[3 * i + 1];
    cloth.vertices[3 * i + 1] = 0.25f;  // horizontal sheet above the sphere
    cloth.vertices[3 * i + 2] = -y - 0.4f;
  }
  TriMesh s = sphere(0.2f, 24, 48, 0.f);
  ClothParams p;
  ClothSim sim(cloth, p);
  sim.set_body(s.vertices, s.faces);
  for (int f = 0; f < 120; ++f) sim.step();
  const auto& x = sim.positions();
  float min_r = 1e9f;
  for (int i = 0; i < cloth.num_vertices(); ++i)
    min_r = std::min(min_r, std::sqrt(x[3 * i] * x[3 * i] + x[3 * i + 1] * x[3 * i + 1] + x[3 * i + 2] * x[3 * i + 2]));
  EXPECT_GT(min_r, 0.2f);                  // nothing inside the sphere
  EXPECT_GT(x[3 * (15 * 31 + 15) + 1], 0.19f);  // the centre rests on top
  EXPECT_LT(sim.max_stretch(), 0.10f);
}

TEST(ClothSim, StrainLimitingRemovesOverStretch) {
  // A sheet stretched 40% along X (as a body pulling cloth apart would leave it)
  // comes back within the limit, with edges near rest length left alone.
  TriMesh cloth = square_cloth(21, 0.4f);
  ClothParams p;
  ClothSim sim(cloth, p);
  std::vector<float> x = sim.positions();
  for (size_t i = 0; i < x.size(); i += 3)
    if (x[i] > 0) x[i] *= 1.8f;  // right half stretched by 80%
  sim.set_positions(x);
  ASSERT_GT(sim.max_stretch(), 0.5f);
  const float after = sim.limit_strain(0.05f, 1000);
  EXPECT_LE(after, 0.056f);  // limit + the 0.005 convergence tolerance
  EXPECT_NEAR(after, sim.max_stretch(), 1e-6f);
  for (float v : sim.positions()) ASSERT_TRUE(std::isfinite(v));
  // Every row's width comes back to about its rest width (0.4 m).
  const auto& y = sim.positions();
  for (int j = 0; j < 21; ++j) {
    const float* a = &y[3 * (21 * j)];
    const float* b = &y[3 * (21 * j + 20)];
    const float w = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
    EXPECT_LE(w, 0.4f * 1.056f) << "row " << j;
    EXPECT_GT(w, 0.4f * 0.8f) << "row " << j;
  }
}

TEST(ClothSim, StrainLimitingKeepsClothOutsideAFreeBody) {
  // Cloth stretched over a sphere: strain limiting with the body present pulls
  // it in but collisions keep it outside where the cloth is not pinched.
  TriMesh s = sphere(0.2f, 24, 48, 0.f);
  TriMesh cloth = square_cloth(31, 0.8f);
  for (int i = 0; i < cloth.num_vertices(); ++i) {
    float y = cloth.vertices[3 * i + 1];
    cloth.vertices[3 * i + 1] = 0.26f;
    cloth.vertices[3 * i + 2] = -y - 0.4f;
  }
  ClothParams p;
  ClothSim sim(cloth, p);
  sim.set_body(s.vertices, s.faces);
  for (int f = 0; f < 60; ++f) sim.step();
  std::vector<float> x = sim.positions();
  for (size_t i = 0; i < x.size(); i += 3) {
    x[i] *= 1.15f;
    x[i + 2] *= 1.15f;
  }
  sim.set_positions(x);
  sim.limit_strain(0.05f, 1000);
  EXPECT_LE(sim.max_stretch(), 0.056f);
  const auto& y = sim.positions();
  float min_r = 1e9f;
  for (size_t i = 0; i < y.size(); i += 3)
    min_r = std::min(min_r, std::sqrt(y[i] * y[i] + y[i + 1] * y[i + 1] + y[i + 2] * y[i + 2]));
  EXPECT_GT(min_r, 0.195f);
}
