// core/fit/soft_render: per-pixel textures from interpolated vertex attributes and the
// per-vertex light visibility (shadows) that scales the diffuse term.
#include <gtest/gtest.h>

#include <vector>

#include "core/fit/soft_render.h"
#include "core/geom/camera.h"

namespace {

// A 2 m square in the z = 0 plane facing a front camera 10 m away; 64 x 64 pixels.
struct Quad {
  std::vector<float> vertices{-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0};
  std::vector<unsigned> faces{0, 1, 2, 0, 2, 3};
  pd::Camera camera = pd::Camera::front_view(64, 64, 200.0, 10.0);
};

}  // namespace

TEST(SoftRender, TextureSeesThePerspectiveCorrectAttributeAtEachPixel) {
  Quad q;
  std::vector<float> attr{-1, 0, 1, 0, 1, 0, -1, 0};  // (world x, 0) per vertex
  pd::SoftMesh m;
  m.vertices = &q.vertices;
  m.faces = &q.faces;
  m.attributes = &attr;
  m.attribute_dim = 2;
  std::vector<float> seen;
  m.texture = [&](const float* a) {
    seen.push_back(a[0]);
    return a[0] > 0 ? std::array<float, 3>{1, 0, 0} : std::array<float, 3>{0, 1, 0};
  };
  pd::SoftLight light;
  light.direction = {0, 0, 1};
  light.ambient = 0.0f;
  light.diffuse = 1.0f;
  const pd::SoftFrame f = pd::soft_render(q.camera, {m}, {}, nullptr, {0, 0, 0}, light);
  ASSERT_FALSE(seen.empty());
  // Pixel column u sees world x = (u - 32) / 20 (the square spans u 12..52).
  EXPECT_EQ(f.rgb.at(20, 32, 0), 0);
  EXPECT_EQ(f.rgb.at(20, 32, 1), 255);
  EXPECT_EQ(f.rgb.at(44, 32, 0), 255);
  EXPECT_EQ(f.rgb.at(44, 32, 1), 0);
  EXPECT_EQ(f.id[32 * 64 + 44], 0);
  EXPECT_EQ(f.id[32 * 64 + 2], -1);
  for (float x : seen) EXPECT_LE(std::abs(x), 1.0f + 1e-5f);
  // Bad attribute count: an error.
  std::vector<float> short_attr{0, 0, 0};
  m.attributes = &short_attr;
  EXPECT_THROW(pd::soft_render(q.camera, {m}, {}), std::exception);
}

TEST(SoftRender, LightVisibilityScalesOnlyTheDiffuseTerm) {
  Quad q;
  pd::SoftMesh m;
  m.vertices = &q.vertices;
  m.faces = &q.faces;
  m.color = {1, 1, 1};
  pd::SoftLight light;
  light.direction = {0, 0, 1};
  light.ambient = 0.25f;
  light.diffuse = 0.5f;
  const pd::SoftFrame lit = pd::soft_render(q.camera, {m}, {}, nullptr, {0, 0, 0}, light);
  m.light_visibility = {0, 0, 0, 0};
  const pd::SoftFrame dark = pd::soft_render(q.camera, {m}, {}, nullptr, {0, 0, 0}, light);
  m.light_visibility = {0.5f, 0.5f, 0.5f, 0.5f};
  const pd::SoftFrame half = pd::soft_render(q.camera, {m}, {}, nullptr, {0, 0, 0}, light);
  EXPECT_NEAR(lit.rgb.at(32, 32, 0), 0.75 * 255, 1.0);
  EXPECT_NEAR(dark.rgb.at(32, 32, 0), 0.25 * 255, 1.0);
  EXPECT_NEAR(half.rgb.at(32, 32, 0), 0.5 * 255, 1.0);
  m.light_visibility = {1, 1};
  EXPECT_THROW(pd::soft_render(q.camera, {m}, {}), std::exception);
}
