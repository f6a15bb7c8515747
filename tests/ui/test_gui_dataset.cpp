// The Dataset step in the real GUI loop: a tiny dataset written here with the
// core/garment/dataset_io.h writer is opened, its garment mesh and points drawn.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/garment/dataset_io.h"
#include "render/scene.h"
#include "tests/ui/gui_test_util.h"
#include "ui/app_state.h"
#include "ui/gui_app.h"
#include "ui/viewport.h"

namespace fs = std::filesystem;
using namespace pd::ui;
using pd::ui::testing::changed_fraction;
using pd::ui::testing::have_display;
using pd::ui::testing::window_options;

namespace {

// A closed-top tube around the torso: rings x segments vertices, quads split in two.
pd::TriMesh tube(int rings, int segments, float radius, float y0, float y1) {
  pd::TriMesh m;
  for (int r = 0; r < rings; ++r)
    for (int k = 0; k < segments; ++k) {
      const float a = 6.2831853f * k / segments;
      m.vertices.insert(m.vertices.end(), {radius * std::cos(a), y0 + (y1 - y0) * r / (rings - 1), radius * std::sin(a)});
    }
  for (int r = 0; r + 1 < rings; ++r)
    for (int k = 0; k < segments; ++k) {
      const int a = r * segments + k, b = r * segments + (k + 1) % segments, c = a + segments, d = b + segments;
      m.faces.insert(m.faces.end(), {a, b, d, a, d, c});
    }
  return m;
}

struct TinyDataset {
  pd::ui::testing::TempDir tmp;
  fs::path dir = tmp.dir;
  int vertices = 0;
  explicit TinyDataset(const std::string& name) : tmp(name) {
    pd::DatasetInfo info;
    info.split = "test";
    for (int o = 0; o < 2; ++o) {
      pd::OutfitData out;
      out.id = "outfit_" + std::to_string(o);
      out.garment_class = o == 0 ? "skirt" : "top";
      out.rest = tube(12, 40, 0.22f + 0.03f * o, o == 0 ? -0.45f : -0.05f, o == 0 ? -0.05f : 0.35f);
      vertices = out.rest.num_vertices();
      out.pieces = {{out.garment_class, 0, vertices}};
      for (int p = 0; p < 3; ++p) {
        pd::PoseSampleData s;
        s.vertices = out.rest.vertices;
        for (size_t i = 0; i < s.vertices.size(); i += 3) s.vertices[i] += 0.05f * p;  // each pose shifts the garment
        s.points.resize(pd::kDatasetPoints * 3);
        for (int i = 0; i < pd::kDatasetPoints; ++i)
          for (int c = 0; c < 3; ++c) s.points[i * 3 + c] = s.vertices[(i % vertices) * 3 + c];
        s.sequence = "test";
        out.samples.push_back(s);
      }
      pd::write_outfit(dir.string(), out);
      info.outfit_ids.push_back(out.id);
    }
    pd::write_dataset_info(dir.string(), info);
  }
};

}  // namespace

TEST(GuiDataset, OpensADatasetAndDrawsTheGarment) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  TinyDataset ds("pd_gui_dataset");
  auto configure_common = [](AppState& s) {
    s.current_step = Step::Dataset;
    s.view.show_outfit = false;  // only the dataset's layers differ between the two runs
    s.view.background = {0.0f, 0.0f, 0.0f};
  };
  // The empty view: no dataset.
  pd::render::RgbaImage empty, shown;
  GuiOptions opt = window_options(4, 1000, 700);
  opt.configure = configure_common;
  opt.on_screenshot = [&](const pd::render::RgbaImage& img) { empty = img; };
  run_gui(opt);

  opt.configure = configure_common;
  opt.dataset_dir = ds.dir.string();  // `pointdrape --dataset DIR`
  opt.on_screenshot = [&](const pd::render::RgbaImage& img) { shown = img; };
  opt.screenshot_path = pd::ui::testing::screenshot_path("gui_dataset.png");
  bool checked = false;
  opt.on_exit = [&](AppState& s, Viewport& v) {
    checked = true;
    ASSERT_TRUE(s.dataset.opened) << s.dataset.error;
    EXPECT_EQ(s.dataset.folder, ds.dir.string());  // persisted in the UI state
    EXPECT_EQ(s.dataset.ids, (std::vector<std::string>{"outfit_0", "outfit_1"}));
    EXPECT_EQ(s.dataset.classes, (std::vector<std::string>{"skirt", "top"}));
    EXPECT_EQ(v.scene().garment.num_vertices(), size_t(ds.vertices));
    EXPECT_TRUE(v.scene().garment.visible);
    EXPECT_EQ(v.scene().garment_points.size(), size_t(pd::kDatasetPoints));
    EXPECT_EQ(s.dataset.frame.num_samples, 3);
    // Another pose: the garment moves, the body takes the sample's parameters.
    ASSERT_TRUE(show_dataset_sample(s, 1, 2));
    EXPECT_EQ(s.dataset.frame.garment_class, "top");
    EXPECT_NEAR(s.dataset.frame.vertices[0] - s.dataset.frame.rest_vertices[0], 0.10f, 1e-5f);
  };
  run_gui(opt);
  EXPECT_TRUE(checked);
  ASSERT_EQ(empty.width, shown.width);
  // The garment (blue) changes the viewport (x 220..620 of 1000) against the empty view.
  const double changed = changed_fraction(empty, shown, 230, 40, 610, 640);
  EXPECT_GT(changed, 0.02) << "the garment is not visible";
  EXPECT_LT(changed, 0.8);
}

TEST(GuiDataset, AFolderThatIsNotADatasetIsAClearError) {
  const fs::path dir = fs::temp_directory_path() / ("pd_not_a_dataset_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  AppState s;
  EXPECT_FALSE(open_dataset(s, dir.string()));
  EXPECT_NE(s.dataset.error.find(dir.string()), std::string::npos) << s.dataset.error;
  EXPECT_FALSE(s.dataset.opened);
  // A dataset.json of another format names the file and the field.
  std::ofstream(dir / "dataset.json") << R"({"format": "something-else", "version": 1, "outfits": []})";
  EXPECT_FALSE(open_dataset(s, dir.string()));
  EXPECT_NE(s.dataset.error.find("dataset.json"), std::string::npos) << s.dataset.error;
  EXPECT_NE(s.dataset.error.find("format"), std::string::npos) << s.dataset.error;
  EXPECT_FALSE(open_dataset(s, (dir / "missing").string()));
  EXPECT_NE(s.dataset.error.find("missing"), std::string::npos);
  fs::remove_all(dir);
}
