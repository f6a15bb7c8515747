// The differentiable point rasteriser: descriptor gradients against finite differences,
// occlusion by the body, K and radius honoured, coverage range, the body layer.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "core/appearance/point_raster.h"
#include "core/util/error.h"

namespace pd {
namespace {

// Identity pose, focal 10 px: a point (x, y, z) lands at u = 10 x / z + cx, v = 10 y / z + cy.
Camera test_camera(int w, int h) {
  Camera c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = 10;
  c.cx = (w - 1) / 2.0;
  c.cy = (h - 1) / 2.0;
  return c;
}

// The world point seen at pixel (u, v) at camera depth z.
void add_point(std::vector<float>& pts, const Camera& c, double u, double v, double z) {
  pts.push_back(float((u - c.cx) / c.fx * z));
  pts.push_back(float((v - c.cy) / c.fy * z));
  pts.push_back(float(z));
}

// A square plane at camera depth z covering the whole image (two triangles).
void plane(const Camera& c, double z, std::vector<float>& v, std::vector<unsigned>& f) {
  v.clear();
  add_point(v, c, -5, -5, z);
  add_point(v, c, c.width + 5, -5, z);
  add_point(v, c, c.width + 5, c.height + 5, z);
  add_point(v, c, -5, c.height + 5, z);
  f = {0, 1, 2, 0, 2, 3};
}

TEST(PointRaster, DescriptorGradientMatchesFiniteDifferences) {
  const Camera cam = test_camera(16, 12);
  torch::manual_seed(1);
  std::vector<float> pts;
  const torch::Tensor uv = torch::rand({60, 2}) * torch::tensor({16.f, 12.f}) - 0.5;
  const torch::Tensor z = 1 + torch::rand({60});
  for (int i = 0; i < 60; ++i) add_point(pts, cam, uv[i][0].item<double>(), uv[i][1].item<double>(), z[i].item<double>());
  PointRasterSettings s;
  s.radius_px = 1.7;
  s.max_per_pixel = 3;
  const torch::Tensor desc = torch::randn({60, 4}).requires_grad_(true);
  const torch::Tensor probe = torch::randn({12, 16, 4});
  auto loss_of = [&](const torch::Tensor& d) {
    // A nonlinear loss, so that the chain rule through grad_features is exercised too.
    return (rasterize_points(cam, pts, d, nullptr, s).features * probe).sin().sum();
  };
  const torch::Tensor grad = torch::autograd::grad({loss_of(desc)}, {desc})[0];
  EXPECT_GT(grad.abs().sum().item<double>(), 0.0);
  torch::NoGradGuard ng;
  const double eps = 1e-2;
  int checked = 0;
  for (int i = 0; i < 60 && checked < 6; i += 7)
    for (int c = 0; c < 4; c += 3) {
      torch::Tensor plus = desc.detach().clone(), minus = desc.detach().clone();
      plus[i][c] += eps;
      minus[i][c] -= eps;
      const double fd = (loss_of(plus).item<double>() - loss_of(minus).item<double>()) / (2 * eps);
      EXPECT_NEAR(grad[i][c].item<double>(), fd, 2e-3 + 2e-2 * std::abs(fd)) << "point " << i << " channel " << c;
      ++checked;
    }
  EXPECT_GE(checked, 6);
}

TEST(PointRaster, BodyOccludesPointsBehindIt) {
  const Camera cam = test_camera(9, 9);
  std::vector<float> v;
  std::vector<unsigned> f;
  plane(cam, 2.0, v, f);
  const BodyRaster body = raster_body(cam, v, f);
  ASSERT_EQ(body.depth.covered(), 81u);
  EXPECT_NEAR(body.depth.at(4, 4), 2.0, 1e-5);
  PointRasterSettings s;  // occlusion_eps 0.015
  auto coverage_at_centre = [&](double z) {
    std::vector<float> pts;
    add_point(pts, cam, 4, 4, z);
    return rasterize_points(cam, pts, torch::ones({1, 2}), &body.depth, s).coverage[4][4][0].item<float>();
  };
  EXPECT_NEAR(coverage_at_centre(1.5), s.opacity, 1e-6);    // in front of the body
  EXPECT_NEAR(coverage_at_centre(2.01), s.opacity, 1e-6);   // on it, within occlusion_eps
  EXPECT_EQ(coverage_at_centre(2.1), 0.f);                  // behind it: dropped
  std::vector<float> pts;
  add_point(pts, cam, 4, 4, 2.1);
  EXPECT_GT(rasterize_points(cam, pts, torch::ones({1, 2}), nullptr, s).coverage[4][4][0].item<float>(), 0.f);
}

TEST(PointRaster, OnlyTheKNearestPointsContribute) {
  const Camera cam = test_camera(5, 5);
  const int n = 10;
  std::vector<float> pts;
  const int depth_order[n] = {7, 2, 9, 0, 5, 1, 8, 3, 6, 4};  // point i at depth 1 + 0.1 * order
  for (int i = 0; i < n; ++i) add_point(pts, cam, 2, 2, 1 + 0.1 * depth_order[i]);
  PointRasterSettings s;
  s.max_per_pixel = 3;
  s.opacity = 0.5;
  const torch::Tensor desc = torch::eye(n);  // point i writes channel i only
  const torch::Tensor f = rasterize_points(cam, pts, desc, nullptr, s).features[2][2];
  const double a = s.opacity;
  for (int i = 0; i < n; ++i) {
    const int k = depth_order[i];
    const double expected = k < 3 ? std::pow(1 - a, k) * a : 0.0;  // T_k a, front to back
    EXPECT_NEAR(f[i].item<double>(), expected, 1e-6) << "point " << i << " at rank " << k;
  }
  const float cov = rasterize_points(cam, pts, desc, nullptr, s).coverage[2][2][0].item<float>();
  EXPECT_NEAR(cov, 1 - std::pow(1 - a, 3), 1e-6);
}

TEST(PointRaster, RadiusHonouredAndOpacityFallsOff) {
  const Camera cam = test_camera(15, 15);
  std::vector<float> pts;
  add_point(pts, cam, 7.3, 6.8, 1.0);
  PointRasterSettings s;
  s.radius_px = 2.5;
  const PointRaster r = rasterize_points(cam, pts, torch::ones({1, 1}), nullptr, s);
  const auto cov = r.coverage.accessor<float, 3>();
  int inside = 0;
  for (int y = 0; y < 15; ++y)
    for (int x = 0; x < 15; ++x) {
      const double d2 = (x - 7.3) * (x - 7.3) + (y - 6.8) * (y - 6.8);
      if (d2 >= s.radius_px * s.radius_px) {
        EXPECT_EQ(cov[y][x][0], 0.f) << x << "," << y;
      } else {
        EXPECT_NEAR(cov[y][x][0], s.opacity * (1 - d2 / (s.radius_px * s.radius_px)), 1e-5) << x << "," << y;
        ++inside;
      }
    }
  EXPECT_GT(inside, 12);
}

TEST(PointRaster, CoverageInUnitRangeAndShapesChannelsLast) {
  const Camera cam = test_camera(32, 24);
  torch::manual_seed(3);
  std::vector<float> pts;
  const torch::Tensor uv = torch::rand({2000, 2}) * torch::tensor({32.f, 24.f});
  for (int i = 0; i < 2000; ++i) add_point(pts, cam, uv[i][0].item<double>(), uv[i][1].item<double>(), 1.0 + 1e-3 * i);
  PointRasterSettings s;
  s.opacity = 0.99;
  const PointRaster r = rasterize_points(cam, pts, torch::rand({2000, 16}), nullptr, s);
  EXPECT_EQ(r.features.sizes(), (std::vector<int64_t>{24, 32, 16}));
  EXPECT_EQ(r.coverage.sizes(), (std::vector<int64_t>{24, 32, 1}));
  EXPECT_GE(r.coverage.min().item<float>(), 0.f);
  EXPECT_LE(r.coverage.max().item<float>(), 1.f);
  EXPECT_GT(r.coverage.mean().item<float>(), 0.9f);
  // Descriptors in [0,1] composited with weights summing to the coverage stay below it.
  EXPECT_TRUE((r.features <= r.coverage + 1e-5).all().item<bool>());
  EXPECT_THROW(rasterize_points(cam, pts, torch::rand({1999, 16}), nullptr, s), Error);
  DepthBuffer wrong(8, 8);
  EXPECT_THROW(rasterize_points(cam, pts, torch::rand({2000, 16}), &wrong, s), Error);
}

TEST(PointRaster, BodyLayerAndRendererInput) {
  const Camera cam = test_camera(10, 8);
  std::vector<float> v;
  std::vector<unsigned> f;
  plane(cam, 2.0, v, f);
  // The plane covers the left half only: move its right vertices to u = 4.5.
  for (int k : {1, 2}) v[size_t(3 * k)] = float((4.5 - cam.cx) / cam.fx * 2.0);
  const BodyRaster body = raster_body(cam, v, f);
  const torch::Tensor vd = (torch::arange(4, torch::kFloat32).unsqueeze(1) * torch::ones({1, 3})).requires_grad_(true);
  const PointRaster b = body_descriptor_image(body, vd);
  EXPECT_EQ(b.features.sizes(), (std::vector<int64_t>{8, 10, 3}));
  EXPECT_EQ(b.coverage[3][2][0].item<float>(), 1.f);
  EXPECT_EQ(b.coverage[3][7][0].item<float>(), 0.f);
  EXPECT_EQ(b.features[3][7].abs().sum().item<float>(), 0.f);
  // Interpolated values lie within the vertex values' range.
  EXPECT_GE(b.features[3][2][0].item<float>(), 0.f);
  EXPECT_LE(b.features[3][2][0].item<float>(), 3.f);
  // d(sum)/d(vertex descriptors): each covered pixel's weights sum to 1.
  const torch::Tensor g = torch::autograd::grad({b.features.sum()}, {vd})[0];
  EXPECT_NEAR(g.sum().item<double>(), 3.0 * b.coverage.sum().item<double>(), 1e-3);

  const torch::Tensor base = renderer_input(PointRaster{}, b);
  EXPECT_EQ(base.sizes(), (std::vector<int64_t>{8, 10, 5}));
  EXPECT_EQ(base.select(2, 3).abs().sum().item<float>(), 0.f);  // no point coverage
  std::vector<float> pts;
  add_point(pts, cam, 2, 3, 1.0);
  PointRasterSettings s;
  const PointRaster p = rasterize_points(cam, pts, torch::full({1, 3}, 10.f), &body.depth, s);
  const torch::Tensor x = renderer_input(p, b);
  const float a = float(s.opacity);
  EXPECT_NEAR(x[3][2][0].item<float>(), 10 * a + (1 - a) * b.features[3][2][0].item<float>(), 1e-4);
  EXPECT_NEAR(x[3][2][3].item<float>(), a, 1e-6);
  EXPECT_EQ(x[3][2][4].item<float>(), 1.f);
  EXPECT_THROW(body_descriptor_image(body, torch::zeros({3, 3})), Error);  // a vertex without a row
}

}  // namespace
}  // namespace pd
