// core/geom: the pinhole camera's project/unproject and the CPU rasteriser.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "core/geom/camera.h"
#include "core/geom/cloud_surface.h"
#include "core/geom/point_index.h"
#include "core/geom/raster.h"
#include "core/geom/rotation.h"
#include "core/util/error.h"

namespace {

pd::Camera test_camera() {
  pd::Camera c = pd::Camera::front_view(64, 48, 100.0, 5.0);
  c.cx = 30.5;
  c.cy = 20.0;
  c.R = pd::axis_angle_to_matrix(0.1, 2.9, -0.2);  // rotated, still looking at the origin from +-Z
  c.t = {0.05, -0.1, 5.0};
  return c;
}

}  // namespace

TEST(Camera, UnprojectInvertsProject) {
  const pd::Camera c = test_camera();
  for (auto X : {std::array<double, 3>{0, 0, 0}, {0.3, -0.2, 0.4}, {-0.5, 0.6, -0.3}}) {
    const auto p = c.project(X);
    const auto Y = c.unproject(p[0], p[1], p[2]);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(Y[k], X[k], 1e-12);
  }
  // A pixel at another depth stays on the same ray: it projects back to the same pixel.
  const auto Y = c.unproject(12.25, 33.5, 2.0);
  const auto q = c.project(Y);
  EXPECT_NEAR(q[0], 12.25, 1e-9);
  EXPECT_NEAR(q[1], 33.5, 1e-9);
  EXPECT_NEAR(q[2], 2.0, 1e-12);
}

TEST(Camera, ResizedKeepsEveryPointOnTheSamePlaceOfTheImage) {
  const pd::Camera c = test_camera();
  const pd::Camera r = c.resized(32, 36);  // x halved, y three quarters
  EXPECT_EQ(r.width, 32);
  EXPECT_EQ(r.height, 36);
  for (auto X : {std::array<double, 3>{0, 0, 0}, {0.3, -0.2, 0.4}, {-0.5, 0.6, -0.3}}) {
    const auto p = c.project(X), q = r.project(X);
    // Pixel centres map to pixel centres: the same fraction of the image from its left/top edge.
    EXPECT_NEAR((q[0] + 0.5) / 32, (p[0] + 0.5) / 64, 1e-12);
    EXPECT_NEAR((q[1] + 0.5) / 36, (p[1] + 0.5) / 48, 1e-12);
    EXPECT_NEAR(q[2], p[2], 1e-12);
  }
}

TEST(Camera, LookAtSeesItsTargetAtTheCentreWithWorldUpOnTop) {
  // From the front it is the front view; from above and to the side the target stays centred.
  const pd::Camera f = pd::Camera::look_at(64, 48, 100.0, {0, 1, 5}, {0, 1, 0});
  const pd::Camera r = pd::Camera::front_view(64, 48, 100.0, 5.0);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(f.R[k], r.R[k], 1e-12);
  EXPECT_NEAR(f.t[1], 1.0, 1e-12);
  EXPECT_NEAR(f.t[2], 5.0, 1e-12);
  const pd::Camera c = pd::Camera::look_at(64, 48, 100.0, {2, 3, 4}, {0.5, 1, -0.2});
  const auto p = c.project({0.5, 1, -0.2});
  EXPECT_NEAR(p[0], 32.0, 1e-9);
  EXPECT_NEAR(p[1], 24.0, 1e-9);
  EXPECT_NEAR(p[2], std::sqrt(1.5 * 1.5 + 4.0 + 4.2 * 4.2), 1e-9);
  EXPECT_LT(c.project({0.5, 1.1, -0.2})[1], 24.0);  // up in the world is up in the image
  double det = c.R[0] * (c.R[4] * c.R[8] - c.R[5] * c.R[7]) - c.R[1] * (c.R[3] * c.R[8] - c.R[5] * c.R[6]) +
               c.R[2] * (c.R[3] * c.R[7] - c.R[4] * c.R[6]);
  EXPECT_NEAR(det, 1.0, 1e-12);
  EXPECT_THROW(pd::Camera::look_at(64, 48, 100.0, {0, 5, 0}, {0, 0, 0}), std::exception);
}

TEST(Rotation, AxisAngleIsARotationAboutItsAxis) {
  const auto R = pd::axis_angle_to_matrix(0.0, 0.0, M_PI / 2);  // +X -> +Y
  EXPECT_NEAR(R[0], 0.0, 1e-15);
  EXPECT_NEAR(R[3], 1.0, 1e-15);
  const auto I = pd::axis_angle_to_matrix(0.0, 0.0, 0.0);
  for (int k = 0; k < 9; ++k) EXPECT_DOUBLE_EQ(I[k], k % 4 == 0 ? 1.0 : 0.0);
  const double a[3] = {0.3, -1.2, 2.0};
  const auto Q = pd::axis_angle_to_matrix(a);
  for (int r = 0; r < 3; ++r) EXPECT_NEAR(Q[3 * r] * a[0] + Q[3 * r + 1] * a[1] + Q[3 * r + 2] * a[2], a[r], 1e-12);
}

TEST(Raster, TriangleCoversThePixelCentresInsideIt) {
  // Right triangle (0,0) (4,0) (0,4): centres with x + y <= 4, x, y >= 0 -> 15 pixels.
  const double u[3] = {0, 4, 0}, v[3] = {0, 0, 4};
  std::vector<int> hit(8 * 8, 0);
  double wsum_err = 0;
  pd::raster_triangle(u, v, 8, 8, [&](const pd::TriangleFragment& f) {
    ++hit[f.pixel];
    EXPECT_EQ(f.pixel, size_t(f.y) * 8 + f.x);
    wsum_err = std::max(wsum_err, std::abs(f.w[0] + f.w[1] + f.w[2] - 1.0));
    // Barycentrics reproduce the pixel centre.
    EXPECT_NEAR(f.w[0] * u[0] + f.w[1] * u[1] + f.w[2] * u[2], f.x, 1e-12);
    EXPECT_NEAR(f.w[0] * v[0] + f.w[1] * v[1] + f.w[2] * v[2], f.y, 1e-12);
  });
  int n = 0;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      EXPECT_EQ(hit[y * 8 + x], x + y <= 4 ? 1 : 0) << x << "," << y;
      n += hit[y * 8 + x];
    }
  EXPECT_EQ(n, 15);
  EXPECT_LT(wsum_err, 1e-12);
  // Either winding covers the same pixels; a degenerate triangle covers none.
  const double u2[3] = {0, 0, 4}, v2[3] = {0, 4, 0};
  int n2 = 0;
  pd::raster_triangle(u2, v2, 8, 8, [&](const pd::TriangleFragment&) { ++n2; });
  EXPECT_EQ(n2, 15);
  const double ud[3] = {0, 2, 4}, vd[3] = {0, 2, 4};
  int nd = 0;
  pd::raster_triangle(ud, vd, 8, 8, [&](const pd::TriangleFragment&) { ++nd; });
  EXPECT_EQ(nd, 0);
}

TEST(Raster, TrianglesAreClippedToTheImage) {
  // A triangle much larger than the image covers every pixel once, none outside.
  const double u[3] = {-100, 300, -100}, v[3] = {-100, -100, 300};
  std::vector<int> hit(10 * 6, 0);
  pd::raster_triangle(u, v, 10, 6, [&](const pd::TriangleFragment& f) {
    ASSERT_GE(f.x, 0);
    ASSERT_LT(f.x, 10);
    ASSERT_GE(f.y, 0);
    ASSERT_LT(f.y, 6);
    ++hit[f.pixel];
  });
  for (int h : hit) EXPECT_EQ(h, 1);
  // Entirely outside: nothing.
  const double uo[3] = {20, 30, 20}, vo[3] = {1, 1, 5};
  int n = 0;
  pd::raster_triangle(uo, vo, 10, 6, [&](const pd::TriangleFragment&) { ++n; });
  EXPECT_EQ(n, 0);
}

TEST(Raster, MeshDepthKeepsTheNearestSurfaceWithPerspectiveDepth) {
  // Two screen-filling quads through a camera, the near one (z = 2) drawn second, then a
  // third one (z = 3) drawn last: the depth buffer keeps 2 everywhere they overlap.
  pd::Camera cam = pd::Camera::front_view(16, 16, 20.0, 0.0);
  cam.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  auto quad = [](double z, double half) {
    return std::vector<float>{float(-half), float(-half), float(z), float(half), float(-half), float(z),
                              float(half),  float(half),  float(z), float(-half), float(half), float(z)};
  };
  std::vector<float> V;
  for (double z : {4.0, 2.0, 3.0}) {
    auto q = quad(z, z);  // each covers the same screen square: |u - cx| <= 20 px
    V.insert(V.end(), q.begin(), q.end());
  }
  std::vector<unsigned> F;
  for (unsigned k = 0; k < 3; ++k)
    for (unsigned id : {0u, 1u, 2u, 0u, 2u, 3u}) F.push_back(4 * k + id);
  pd::DepthBuffer depth(16, 16);
  std::vector<size_t> face_at(256, 99);
  pd::raster_mesh(pd::project_points(cam, V), F, 16, 16, 1e-3, "test", [&](const pd::MeshFragment& f) {
    if (depth.test_and_set(f.pixel, f.depth)) face_at[f.pixel] = f.face;
  });
  EXPECT_EQ(depth.covered(), 256u);
  for (size_t p = 0; p < 256; ++p) {
    EXPECT_FLOAT_EQ(depth.depth[p], 2.0f);
    EXPECT_TRUE(face_at[p] == 2 || face_at[p] == 3);
  }
  // A tilted triangle: perspective-correct depth is the ray's hit, not the screen-linear mix.
  const std::vector<float> T = {-1, -1, 2, 1, -1, 2, 0, 1, 6};
  pd::DepthBuffer d2(16, 16);
  const pd::ScreenPoints s = pd::project_points(cam, T);
  pd::raster_mesh(s, {0, 1, 2}, 16, 16, 1e-3, "test", [&](const pd::MeshFragment& f) {
    d2.test_and_set(f.pixel, f.depth);
    // The world point of the fragment lies on the triangle's plane: y = (z - 2) / 2 - 1.
    const auto X = cam.unproject(f.x, f.y, f.depth);
    EXPECT_NEAR(X[1], (X[2] - 2.0) / 2.0 - 1.0, 1e-5);
    const auto p = f.triangle->attribute_weights(f.w);
    EXPECT_NEAR(p[0] + p[1] + p[2], 1.0, 1e-12);
  });
  EXPECT_GT(d2.covered(), 0u);
  // Near culling and bad face ids.
  const std::vector<float> behind = {-1, -1, -2, 1, -1, -2, 0, 1, -2};
  int n = 0;
  pd::raster_mesh(pd::project_points(cam, behind), {0, 1, 2}, 16, 16, 1e-3, "test",
                  [&](const pd::MeshFragment&) { ++n; });
  EXPECT_EQ(n, 0);
  EXPECT_THROW(pd::raster_mesh(s, {0, 1, 7}, 16, 16, 1e-3, "test", [](const pd::MeshFragment&) {}), std::exception);
}

TEST(Raster, PointsAreDiscsOfTheirPixelRadius) {
  std::vector<int> hit(20 * 20, 0);
  pd::raster_point(10.0, 10.0, 2.0, 20, 20, [&](int x, int y, size_t p) {
    EXPECT_EQ(p, size_t(y) * 20 + x);
    ++hit[p];
  });
  int n = 0;
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) {
      const int d2 = (x - 10) * (x - 10) + (y - 10) * (y - 10);
      EXPECT_EQ(hit[y * 20 + x], d2 <= 4 ? 1 : 0) << x << "," << y;
      n += hit[y * 20 + x];
    }
  EXPECT_EQ(n, 13);  // radius 2 on integer centres: 1 + 4 + 4 + 4
  // Radius 0.5 at a pixel centre: that pixel only; a fractional radius uses its ceiling's window.
  int one = 0;
  pd::raster_point(3.0, 4.0, 0.5f, 20, 20, [&](int x, int y, size_t) {
    EXPECT_EQ(x, 3);
    EXPECT_EQ(y, 4);
    ++one;
  });
  EXPECT_EQ(one, 1);
  // Clipped at the image border: a point at the corner keeps only its in-image quarter.
  int corner = 0;
  pd::raster_point(0.0, 0.0, 1.5, 20, 20, [&](int x, int y, size_t) {
    EXPECT_GE(x, 0);
    EXPECT_GE(y, 0);
    ++corner;
  });
  EXPECT_EQ(corner, 4);  // (0,0) (1,0) (0,1) (1,1)
  int outside = 0;
  pd::raster_point(-5.0, 30.0, 2.0, 20, 20, [&](int, int, size_t) { ++outside; });
  EXPECT_EQ(outside, 0);
}

TEST(Camera, OrbitViewLooksAtItsTargetAndFramesTheExtent) {
  const std::array<double, 3> target{0.1, 0.9, -0.2};
  for (double yaw : {0.0, 90.0, 200.0})
    for (double elev : {0.0, 20.0}) {
      pd::Camera c = pd::Camera::orbit_view(200, 100, target, 1.7, yaw, elev, 0.85, 1000.0);
      auto p = c.project(target);
      EXPECT_NEAR(p[0], c.cx, 1e-9);
      EXPECT_NEAR(p[1], c.cy, 1e-9);
      // 1.7 m at the target's depth spans 85 % of the image height.
      EXPECT_NEAR(1000.0 * 1.7 / p[2], 0.85 * 100, 1e-6);
      // World +Y is up in the image: a point above the target projects above it.
      auto up = c.project({target[0], target[1] + 0.1, target[2]});
      EXPECT_LT(up[1], p[1]);
      // The rotation is orthonormal.
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          double d = 0;
          for (int k = 0; k < 3; ++k) d += c.R[3 * i + k] * c.R[3 * j + k];
          EXPECT_NEAR(d, i == j ? 1.0 : 0.0, 1e-12);
        }
    }
  // Yaw 0, no elevation: the front view's rotation.
  pd::Camera f = pd::Camera::orbit_view(64, 64, target, 1.0, 0.0);
  pd::Camera front = pd::Camera::front_view(64, 64);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(f.R[k], front.R[k], 1e-12);
  // Yaw 90: seen from +X, so a point at +X of the target is nearer the camera.
  pd::Camera side = pd::Camera::orbit_view(64, 64, target, 1.0, 90.0);
  EXPECT_LT(side.project({target[0] + 0.2, target[1], target[2]})[2], side.project(target)[2]);
}

// ---------------------------------------------------------------- cloud thickness and planes
namespace {

// N points on the square [-0.5, 0.5]^2 of the plane z = 0 (tilted by R), with Gaussian noise of
// `sigma` metres along the plane's normal.
std::vector<float> noisy_plane(int n, double sigma, unsigned seed, std::vector<double>* offsets = nullptr) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::normal_distribution<double> g(0.0, sigma);
  const auto R = pd::axis_angle_to_matrix(0.4, -0.3, 0.2);
  std::vector<float> p;
  for (int i = 0; i < n; ++i) {
    const double x = u(rng), y = u(rng), z = sigma > 0 ? g(rng) : 0.0;
    if (offsets) offsets->push_back(z);
    p.push_back(float(R[0] * x + R[1] * y + R[2] * z));
    p.push_back(float(R[3] * x + R[4] * y + R[5] * z));
    p.push_back(float(R[6] * x + R[7] * y + R[8] * z));
  }
  return p;
}

double plane_rms(const std::vector<float>& p) {  // RMS distance to the plane of noisy_plane
  const auto R = pd::axis_angle_to_matrix(0.4, -0.3, 0.2);
  double s = 0;
  for (size_t i = 0; i < p.size() / 3; ++i) {
    const double z = R[2] * p[3 * i] + R[5] * p[3 * i + 1] + R[8] * p[3 * i + 2];  // (R^T p).z
    s += z * z;
  }
  return std::sqrt(s / double(p.size() / 3));
}

}  // namespace

TEST(CloudSurface, ThicknessIsTheNoiseAcrossTheSurface) {
  EXPECT_LT(pd::cloud_thickness(noisy_plane(4000, 0.0, 1)), 1e-6);
  for (double sigma : {0.001, 0.004}) {
    const double t = pd::cloud_thickness(noisy_plane(4000, sigma, 2));
    // 16 neighbours' RMS to their own best plane: a little under sigma (the plane fits the noise).
    EXPECT_GT(t, 0.6 * sigma) << sigma;
    EXPECT_LT(t, 1.1 * sigma) << sigma;
  }
  std::vector<float> per;
  pd::cloud_thickness(noisy_plane(500, 0.002, 3), 16, &per);
  EXPECT_EQ(per.size(), 500u);
}

TEST(CloudSurface, ThicknessOfASmoothCurvedSurfaceIsSmall) {
  // A sphere of radius 0.3 m, 6000 points: curvature over a 16-point patch only.
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<float> p;
  for (int i = 0; i < 6000; ++i) {
    double x = g(rng), y = g(rng), z = g(rng), r = std::sqrt(x * x + y * y + z * z);
    for (double c : {x, y, z}) p.push_back(float(0.3 * c / r));
  }
  EXPECT_LT(pd::cloud_thickness(p), 6e-4);  // the sag of a 16-point patch of the sphere
  // Projected onto their local surfaces, points stay on the sphere (to 1 mm) and are not shrunk
  // toward the centre (a plane through 24 neighbours' mean would take ~1 mm off the radius).
  const auto q = pd::project_to_local_surfaces(p, 24);
  double worst = 0, mean_r = 0;
  for (size_t i = 0; i < q.size() / 3; ++i) {
    const double r = std::sqrt(q[3 * i] * q[3 * i] + q[3 * i + 1] * q[3 * i + 1] + q[3 * i + 2] * q[3 * i + 2]);
    worst = std::max(worst, std::abs(r - 0.3));
    mean_r += r / double(q.size() / 3);
  }
  EXPECT_LT(worst, 1e-3);
  EXPECT_NEAR(mean_r, 0.3, 2e-4);
}

TEST(CloudSurface, ProjectionOntoLocalSurfacesSharpensANoisyPlane) {
  const std::vector<float> p = noisy_plane(4000, 0.004, 5);
  const std::vector<float> q = pd::project_to_local_surfaces(p, 24);
  ASSERT_EQ(q.size(), p.size());
  EXPECT_NEAR(plane_rms(p), 0.004, 4e-4);
  EXPECT_LT(plane_rms(q), 0.5 * plane_rms(p));          // across the surface: much thinner
  EXPECT_LT(pd::cloud_thickness(q), 0.5 * pd::cloud_thickness(p));
  const std::vector<float> half = pd::project_to_local_surfaces(p, 24, 0.5);
  EXPECT_LT(plane_rms(half), plane_rms(p));
  EXPECT_GT(plane_rms(half), plane_rms(q));            // half the step: in between
  EXPECT_EQ(pd::project_to_local_surfaces(p, 24, 0.0), p);  // no step: unchanged
  EXPECT_THROW(pd::project_to_local_surfaces(p, 2), pd::Error);
  EXPECT_THROW(pd::project_to_local_surfaces(p, 16, 1.5), pd::Error);
}

TEST(PointIndex, NearestFindsTheClosestPointsInOrder) {
  const std::vector<float> p = noisy_plane(300, 0.01, 6);
  const pd::PointIndex index(p);
  EXPECT_EQ(index.size(), 300u);
  const float q[3] = {0.05f, -0.1f, 0.02f};
  std::vector<uint32_t> ids;
  std::vector<float> d2;
  index.nearest(q, 5, ids, d2);
  ASSERT_EQ(ids.size(), 5u);
  std::vector<float> all;
  for (size_t i = 0; i < 300; ++i) {
    const float dx = p[3 * i] - q[0], dy = p[3 * i + 1] - q[1], dz = p[3 * i + 2] - q[2];
    all.push_back(dx * dx + dy * dy + dz * dz);
  }
  std::sort(all.begin(), all.end());
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(d2[k], all[k], 1e-9f);
  EXPECT_NEAR(index.nearest_dist2(q), all[0], 1e-9f);
}

TEST(CloudSurface, NormalsAreThoseOfTheLocalPlane) {
  // The tilted plane of noisy_plane: every normal is its normal, up to the sign.
  const auto R = pd::axis_angle_to_matrix(0.4, -0.3, 0.2);
  const std::vector<float> plane = noisy_plane(2000, 0.0, 4);
  const std::vector<float> n = pd::cloud_normals(plane, 16);
  ASSERT_EQ(n.size(), plane.size());
  double worst = 1;
  for (size_t i = 0; i < n.size() / 3; ++i) {
    const double len = std::sqrt(n[3 * i] * n[3 * i] + n[3 * i + 1] * n[3 * i + 1] + n[3 * i + 2] * n[3 * i + 2]);
    EXPECT_NEAR(len, 1.0, 1e-5);
    worst = std::min(worst, std::abs(R[2] * n[3 * i] + R[5] * n[3 * i + 1] + R[8] * n[3 * i + 2]));  // . R e_z
  }
  EXPECT_GT(worst, 0.999);
  // A sphere of radius 0.3: the normals are radial.
  std::mt19937 rng(5);
  std::normal_distribution<float> g(0.f, 1.f);
  std::vector<float> sphere;
  for (int i = 0; i < 3000; ++i) {
    float v[3] = {g(rng), g(rng), g(rng)};
    const float l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (float c : v) sphere.push_back(0.3f * c / l);
  }
  const std::vector<float> sn = pd::cloud_normals(sphere, 16);
  worst = 1;
  for (size_t i = 0; i < sn.size() / 3; ++i) {
    const double d = (sphere[3 * i] * sn[3 * i] + sphere[3 * i + 1] * sn[3 * i + 1] + sphere[3 * i + 2] * sn[3 * i + 2]) / 0.3;
    worst = std::min(worst, std::abs(d));
  }
  EXPECT_GT(worst, 0.98);
  EXPECT_EQ(pd::cloud_normals({0, 0, 0, 1, 0, 0}, 16), std::vector<float>(6, 0.0f));
}
