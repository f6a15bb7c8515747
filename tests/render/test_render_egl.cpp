// Offscreen rendering through EGL surfaceless (no X): silhouette of the default
// body, point splats, image backdrop alignment, dirty-flag uploads, PNG I/O and
// the `pointdrape render` command.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/body/body.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "render/body_view.h"
#include "render/context.h"
#include "render/framebuffer.h"
#include "render/scene.h"

namespace fs = std::filesystem;
using namespace pd::render;

namespace {

GlContext& gl() {
  static std::unique_ptr<GlContext> ctx = create_headless_context();
  ctx->make_current();
  return *ctx;
}

RgbaImage draw(Scene& scene, const pd::Camera& cam, int w, int h, int samples = 1) {
  Framebuffer fb(w, h, samples);
  fb.bind();
  scene.draw(cam, 0, 0, w, h);
  return fb.read();
}

std::vector<uint8_t> mask_not(const RgbaImage& img, const glm::vec3& bg) {
  std::vector<uint8_t> m(static_cast<size_t>(img.width) * img.height);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const uint8_t* p = img.at(x, y);
      int d = 0;
      for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(p[c]) - int(std::lround(bg[c] * 255))));
      m[y * img.width + x] = d > 24;
    }
  return m;
}

double iou(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  size_t i = 0, u = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    i += a[k] && b[k];
    u += a[k] || b[k];
  }
  return u ? double(i) / double(u) : 0.0;
}

// Reference silhouette: every projected triangle filled on the CPU (pixel centres).
std::vector<uint8_t> cpu_silhouette(const std::vector<float>& v, const std::vector<unsigned>& f,
                                    const pd::Camera& cam) {
  const int W = cam.width, H = cam.height;
  std::vector<uint8_t> m(static_cast<size_t>(W) * H, 0);
  std::vector<glm::vec2> p(v.size() / 3);
  for (size_t i = 0; i < p.size(); ++i) p[i] = project(cam, {v[i * 3], v[i * 3 + 1], v[i * 3 + 2]});
  for (size_t t = 0; t + 2 < f.size(); t += 3) {
    const glm::vec2 a = p[f[t]], b = p[f[t + 1]], c = p[f[t + 2]];
    const float area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if (std::abs(area) < 1e-9f) continue;
    const int x0 = std::max(0, int(std::floor(std::min({a.x, b.x, c.x})))),
              x1 = std::min(W - 1, int(std::ceil(std::max({a.x, b.x, c.x}))));
    const int y0 = std::max(0, int(std::floor(std::min({a.y, b.y, c.y})))),
              y1 = std::min(H - 1, int(std::ceil(std::max({a.y, b.y, c.y}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const glm::vec2 q(x, y);
        const float w0 = ((b.x - q.x) * (c.y - q.y) - (b.y - q.y) * (c.x - q.x)) / area;
        const float w1 = ((c.x - q.x) * (a.y - q.y) - (c.y - q.y) * (a.x - q.x)) / area;
        const float w2 = 1.0f - w0 - w1;
        if (w0 >= 0 && w1 >= 0 && w2 >= 0) m[y * W + x] = 1;
      }
  }
  return m;
}

}  // namespace

TEST(RenderEgl, HeadlessContextIsOpenGL33Core) {
  GlContext& c = gl();
  EXPECT_TRUE(c.headless());
  EXPECT_FALSE(c.renderer().empty());
  GLint major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  EXPECT_GE(major * 10 + minor, 33) << c.version();
}

TEST(RenderEgl, TPoseSilhouetteCoversTheMeshAndIsSymmetric) {
  gl();
  const pd::Body body(pd::asset_path("body/default.npz"));
  const pd::PosedBody posed = body.pose(pd::pose_preset("t-pose"));
  Scene scene;
  scene.background = {0, 0, 0};  // the shaded body is never black (ambient term), but can be near white
  scene.body.set_geometry(posed.vertices, posed.normals);
  scene.body.set_faces(body.faces());
  glm::vec3 lo, hi;
  bounds(posed.vertices, lo, hi);
  OrbitCamera orbit;
  orbit.frame(lo, hi, 1.0f, 1.1f);
  orbit.target.x = 0.0f;  // the body's symmetry plane is x = 0: mirror about the image centre column
  const pd::Camera cam = orbit.pinhole(256, 256);
  const RgbaImage img = draw(scene, cam, 256, 256);
  const auto mask = mask_not(img, scene.background);
  const auto expected = cpu_silhouette(posed.vertices, body.faces(), cam);

  size_t area = std::count(mask.begin(), mask.end(), 1);
  size_t expected_area = std::count(expected.begin(), expected.end(), 1);
  ASSERT_GT(expected_area, 2000u);
  EXPECT_NEAR(double(area) / expected_area, 1.0, 0.03);
  EXPECT_GT(iou(mask, expected), 0.97);

  std::vector<uint8_t> mirrored(mask.size());
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x) mirrored[y * 256 + x] = mask[y * 256 + (255 - x)];
  EXPECT_GT(iou(mask, mirrored), 0.95);

  // T-pose: the arm span is about the body height.
  int xmin = 256, xmax = -1, ymin = 256, ymax = -1;
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x)
      if (mask[y * 256 + x]) xmin = std::min(xmin, x), xmax = std::max(xmax, x), ymin = std::min(ymin, y),
                             ymax = std::max(ymax, y);
  const double ratio = double(xmax - xmin + 1) / double(ymax - ymin + 1);
  EXPECT_GT(ratio, 0.8);
  EXPECT_LT(ratio, 1.2);
}

TEST(RenderEgl, PointLayerDrawsSplatsAtTheProjectedPoints) {
  gl();
  OrbitCamera orbit;
  orbit.distance = 3.0f;
  const pd::Camera cam = orbit.pinhole(200, 160);
  const std::vector<float> pts = {0.0f, 0.0f, 0.0f, 0.3f, 0.2f, 0.0f, -0.4f, -0.25f, 0.1f, 0.2f, -0.3f, -0.2f};
  Scene scene;
  scene.background = {0, 0, 0};
  scene.points.set_points(pts);
  scene.points.coloring = PointColoring::Uniform;
  scene.points.color = {1, 0, 0};
  scene.points.shaded = false;
  auto count_red = [&](float size, std::vector<glm::vec2>* centres) {
    scene.points.size_px = size;
    const RgbaImage img = draw(scene, cam, 200, 160);
    int red = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) {
        const uint8_t* p = img.at(x, y);
        const bool is_red = p[0] > 200 && p[1] < 30 && p[2] < 30;
        red += is_red;
        if (centres && is_red) {
          float best = 1e9f;
          for (const glm::vec2& c : *centres) best = std::min(best, glm::length(glm::vec2(x, y) - c));
          EXPECT_LE(best, size * 0.5f + 1.5f) << "stray red pixel at " << x << "," << y;
        }
      }
    if (centres)
      for (const glm::vec2& c : *centres) {
        const uint8_t* p = img.at(int(std::lround(c.x)), int(std::lround(c.y)));
        EXPECT_GT(p[0], 200) << "no splat at " << c.x << "," << c.y;
      }
    return red;
  };
  std::vector<glm::vec2> centres;
  for (size_t i = 0; i < pts.size(); i += 3) centres.push_back(project(cam, {pts[i], pts[i + 1], pts[i + 2]}));
  const int big = count_red(10.0f, &centres);
  const int small = count_red(4.0f, &centres);
  EXPECT_NEAR(big, 4 * M_PI * 25.0, 4 * M_PI * 25.0 * 0.35);
  EXPECT_LT(small, big / 3);

  // Colour by index: the first point gets the cold end of the ramp, the last the warm end.
  scene.points.coloring = PointColoring::Index;
  scene.points.size_px = 8.0f;
  const RgbaImage img = draw(scene, cam, 200, 160);
  const uint8_t* first = img.at(int(std::lround(centres[0].x)), int(std::lround(centres[0].y)));
  const uint8_t* last = img.at(int(std::lround(centres[3].x)), int(std::lround(centres[3].y)));
  EXPECT_GT(first[2], first[0]);
  EXPECT_GT(last[0], last[2]);
}

TEST(RenderEgl, ImageBackdropLinesUpWithTheProjectedPoint) {
  gl();
  pd::Camera cam;  // a photo's camera: 160x120, off-centre principal point, rotated
  cam.width = 160;
  cam.height = 120;
  cam.fx = cam.fy = 300.0f;
  cam.cx = 70.0f;
  cam.cy = 66.0f;
  const float a = 0.2f;
  set_pose(cam, glm::mat3(std::cos(a), 0, -std::sin(a), 0, 1, 0, std::sin(a), 0, std::cos(a)), {0.05f, -0.1f, 5.0f});
  const glm::vec3 X(0.3f, 0.25f, 0.1f);
  const glm::vec2 p = project(cam, X);
  const int pu = int(std::lround(p.x)), pv = int(std::lround(p.y));
  ASSERT_TRUE(pu > 10 && pu < 150 && pv > 10 && pv < 110);
  // Grey photo with a 7x7 magenta marker centred on the pixel X projects to.
  std::vector<uint8_t> photo(160 * 120 * 4, 100);
  for (int y = pv - 3; y <= pv + 3; ++y)
    for (int x = pu - 3; x <= pu + 3; ++x) {
      uint8_t* q = &photo[(y * 160 + x) * 4];
      q[0] = 255, q[1] = 0, q[2] = 255;
    }
  for (size_t i = 3; i < photo.size(); i += 4) photo[i] = 255;

  Scene scene;
  scene.background = {0, 0, 0};
  scene.backdrop.set_image(160, 120, photo);
  scene.backdrop.camera = cam;
  scene.overlay.set_points({X.x, X.y, X.z}, {0, 1, 0});
  scene.overlay.point_size_px = 3.0f;
  for (auto [w, h] : {std::pair{160, 120}, std::pair{480, 240}}) {  // native size, and scaled 2x + letterboxed
    Framebuffer fb(w, h, 1);
    fb.bind();
    scene.draw_image_view(0, 0, w, h);
    const RgbaImage img = fb.read();
    glm::vec4 rect;
    const glm::vec2 q = project(fit_to_viewport(cam, w, h, &rect), X);
    const int qu = int(std::lround(q.x)), qv = int(std::lround(q.y));
    const uint8_t* c = img.at(qu, qv);
    EXPECT_TRUE(c[1] > 200 && c[0] < 60) << w << "x" << h << ": overlay point not at " << qu << "," << qv;
    const float s = (rect.z - rect.x) / 160.0f;
    const int off = int(std::lround(2.8f * s));  // inside the marker, outside the 3 px overlay dot
    for (auto [dx, dy] : {std::pair{off, 0}, std::pair{-off, 0}, std::pair{0, off}, std::pair{0, -off}}) {
      const uint8_t* m = img.at(qu + dx, qv + dy);
      EXPECT_TRUE(m[0] > 200 && m[1] < 60 && m[2] > 200) << w << "x" << h << ": marker missing at offset " << dx
                                                         << "," << dy;
    }
    const uint8_t* corner = img.at(int(rect.x) + 2, int(rect.y) + 2);
    EXPECT_NEAR(corner[0], 100, 3);
    if (rect.x >= 4) EXPECT_EQ(img.at(1, h / 2)[0], 0);  // letterbox bar shows the background
  }
}

TEST(RenderEgl, BuffersUploadOnlyWhenChanged) {
  gl();
  Scene scene;
  scene.points.set_points({0, 0, 0, 0.1f, 0.1f, 0.1f});
  const pd::Camera cam = OrbitCamera{}.pinhole(64, 64);
  draw(scene, cam, 64, 64);
  draw(scene, cam, 64, 64);
  EXPECT_EQ(scene.points.position_buffer().upload_count(), 1);
  scene.points.set_points({0, 0, 0, 0.2f, 0.1f, 0.1f});
  EXPECT_TRUE(scene.points.position_buffer().dirty());
  draw(scene, cam, 64, 64);
  EXPECT_EQ(scene.points.position_buffer().upload_count(), 2);
  EXPECT_FALSE(scene.points.position_buffer().dirty());
}

TEST(RenderEgl, BadInputIsAClearError) {
  gl();
  EXPECT_THROW(Framebuffer(0, 10), pd::Error);
  try {
    ShaderProgram::from_source("broken", "#version 330 core\nvoid main() { gl_Position = vec4(1); }",
                               "#version 330 core\nout vec4 c; void main() { c = undefined_name; }");
    FAIL() << "expected a compile error";
  } catch (const pd::Error& e) {
    EXPECT_NE(std::string(e.what()).find("broken"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("compile"), std::string::npos);
  }
  EXPECT_THROW(embedded_shader("nope.frag"), pd::Error);
  Scene scene;
  EXPECT_THROW(scene.points.set_points({1, 2}), pd::Error);
  EXPECT_THROW(scene.body.set_geometry({0, 0, 0}, {}), pd::Error);
}

TEST(RenderEgl, PngRoundTrip) {
  RgbaImage img;
  img.width = 7;
  img.height = 5;
  img.rgba.resize(7 * 5 * 4);
  for (size_t i = 0; i < img.rgba.size(); ++i) img.rgba[i] = static_cast<uint8_t>((i * 37) % 251);
  for (size_t i = 3; i < img.rgba.size(); i += 4) img.rgba[i] = 255;
  const fs::path path = fs::temp_directory_path() / ("pd_render_png_" + std::to_string(::getpid()) + ".png");
  save_png(img, path.string());
  const RgbaImage back = load_image(path.string());
  fs::remove(path);
  EXPECT_EQ(back.width, 7);
  EXPECT_EQ(back.height, 5);
  EXPECT_EQ(back.rgba, img.rgba);
  EXPECT_THROW(load_image("/nonexistent/x.png"), pd::Error);
}

namespace {
int run(const std::string& cmd, std::string* output = nullptr) {
  std::string full = cmd + " 2>&1";
  FILE* p = popen(full.c_str(), "r");
  if (!p) return -1;
  char buf[512];
  std::string out;
  while (fgets(buf, sizeof buf, p)) out += buf;
  int rc = pclose(p);
  if (output) *output = out;
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}
}  // namespace

TEST(RenderCommand, WritesAPngOfTheRequestedSize) {
  const fs::path out = fs::temp_directory_path() / ("pd_render_cmd_" + std::to_string(::getpid()) + ".png");
  std::string log;
  // No DISPLAY: the command must not need X.
  const int rc = run(std::string("env -u DISPLAY -u WAYLAND_DISPLAY ") + PD_TEST_BINARY +
                         " render --preset walk --size 120x200 --points --out " + out.string(),
                     &log);
  ASSERT_EQ(rc, 0) << log;
  const RgbaImage img = load_image(out.string());
  fs::remove(out);
  EXPECT_EQ(img.width, 120);
  EXPECT_EQ(img.height, 200);
  const auto mask = mask_not(img, {1, 1, 1});
  const double coverage = double(std::count(mask.begin(), mask.end(), 1)) / mask.size();
  EXPECT_GT(coverage, 0.05);
  EXPECT_LT(coverage, 0.7);
}

TEST(RenderCommand, BadOptionsFailWithAMessage) {
  std::string log;
  EXPECT_NE(run(std::string(PD_TEST_BINARY) + " render --size 12by4 --out /tmp/pd_never.png", &log), 0);
  EXPECT_NE(log.find("--size"), std::string::npos) << log;
  EXPECT_NE(run(std::string(PD_TEST_BINARY) + " render --preset no-such-pose --out /tmp/pd_never.png", &log), 0);
  EXPECT_NE(log.find("no-such-pose"), std::string::npos) << log;
  EXPECT_NE(run(std::string(PD_TEST_BINARY) + " render --betas 1,x --out /tmp/pd_never.png", &log), 0);
  EXPECT_NE(log.find("--betas"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists("/tmp/pd_never.png"));
}
