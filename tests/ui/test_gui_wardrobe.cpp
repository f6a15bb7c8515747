// The Outfit step's semantic sliders and wardrobe in the real GUI loop: a slider moves the
// code along its direction and re-drapes; outfits are kept, applied, blended and combined.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <thread>

#include "tests/ui/gui_test_util.h"
#include "ui/app_state.h"
#include "ui/gui_app.h"
#include "ui/viewport.h"

using namespace pd::ui;
using pd::ui::testing::have_display;
using pd::ui::testing::max_abs_diff;
using pd::ui::testing::window_options;

TEST(GuiWardrobe, SlidersKeepApplyBlendAndCombineDriveTheOutfit) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY (run under xvfb-run)";
  TempDir tmp("gui_wardrobe");
  const int frames = 60;
  GuiOptions opt = window_options(frames, 1200, 800);
  opt.screenshot_path = pd::ui::testing::screenshot_path("wardrobe_panel.png");
  opt.configure = [&](AppState& s) {
    s.current_step = Step::Outfit;
    s.view.show_outfit = true;
    s.wardrobe.folder = (tmp.dir / "wardrobe").string();
  };
  std::vector<float> skirt, dress, slid, blended, lengthened;
  std::string slider_class, blend_class, failure;
  int skirt_index = -1, dress_index = -1;
  opt.on_frame = [&](AppState& s, int i) {
    auto step = [&](const char* what, auto&& f) {
      if (!guarded(s, what, f) && failure.empty()) failure = std::string(what) + ": " + s.modal_message;
    };
    const auto& classes = s.outfit.model.training_classes;
    if (i == 0) {
      skirt_index = static_cast<int>(std::find(classes.begin(), classes.end(), "skirt") - classes.begin());
      dress_index = static_cast<int>(std::find(classes.begin(), classes.end(), "dress") - classes.begin());
      if (skirt_index >= static_cast<int>(classes.size()) || dress_index >= static_cast<int>(classes.size())) {
        failure = "the shipped model lists no skirt or dress";
        return;
      }
      step("select skirt", [&] { select_training_outfit(s, skirt_index); });
      skirt = s.outfit.code;
    } else if (i == 2) {
      const auto sliders = available_outfit_sliders(s);
      slider_class = s.semantic.outfit_class;
      step("longer", [&] { set_semantic_slider(s, "longer", 0.8f); });
      slid = s.outfit.code;
    } else if (i == 10) {
      step("keep skirt", [&] { set_outfit_code(s, skirt); save_outfit_to_wardrobe(s, "skirt one"); });
      step("select dress", [&] { select_training_outfit(s, dress_index); });
      dress = s.outfit.code;
      step("keep dress", [&] { save_outfit_to_wardrobe(s, "dress two"); });
    } else if (i == 12) {
      // Items are listed by name: "dress two" (0), "skirt one" (1).
      step("apply skirt", [&] { apply_wardrobe_item(s, 1); });
      s.wardrobe.other = 0;
      step("blend", [&] { blend_wardrobe_items(s, 0.5f); });
      blended = s.outfit.code;
    } else if (i == 20) {
      // A semantic slider on the blend: it starts from the blended code.
      available_outfit_sliders(s);
      blend_class = s.semantic.outfit_class;
      step("longer on the blend", [&] { set_semantic_slider(s, "longer", 0.6f); });
      lengthened = s.outfit.code;
    } else if (i == frames - 2) {
      while (s.drape_worker.busy()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  };
  bool checked = false;
  opt.on_exit = [&](AppState& s, Viewport&) {
    checked = true;
    ASSERT_TRUE(failure.empty()) << failure;
    ASSERT_EQ(s.outfit.model.status, DrapeModelInfo::Status::Ready) << s.outfit.model.error;
    EXPECT_TRUE(s.semantic.error.empty()) << s.semantic.error;
    EXPECT_EQ(slider_class, "skirt");
    const pd::OutfitSlider* longer = s.semantic.sliders.find("longer", "skirt");
    ASSERT_NE(longer, nullptr);
    EXPECT_EQ(slid, pd::apply_outfit_slider(skirt, *longer, 0.8));
    ASSERT_EQ(s.wardrobe.items.size(), 2u);
    EXPECT_EQ(s.wardrobe.items[1].code, skirt);
    EXPECT_EQ(s.wardrobe.items[0].code, dress);
    EXPECT_EQ(s.wardrobe.items[1].outfit_class, "skirt");
    EXPECT_EQ(blended, pd::blend_outfit_codes(skirt, dress, 0.5));
    // The slider moved the blend along the blend's class's direction; the viewport shows its drape.
    const pd::OutfitSlider* blend_longer = s.semantic.sliders.find("longer", blend_class);
    ASSERT_NE(blend_longer, nullptr) << blend_class;
    EXPECT_EQ(lengthened, pd::apply_outfit_slider(blended, *blend_longer, 0.6f));
    EXPECT_EQ(s.outfit.code, lengthened);
    const auto d = s.drape_worker.draper();
    ASSERT_TRUE(d);
    const std::array<float, 3> orient = {s.params.pose[0], s.params.pose[1], s.params.pose[2]};
    EXPECT_LT(max_abs_diff(d->drape(lengthened, s.drape_points, orient), s.outfit.points), 1e-4);
    // Then the top of the skirt outfit with the bottom of the dress outfit.
    ASSERT_TRUE(guarded(s, "combine", [&] { combine_wardrobe_items(s); }));
    EXPECT_TRUE(s.wardrobe.combined_shown);
    EXPECT_GT(s.outfit.points.size(), 1000u * 3);
    // Undo goes back through the edits (the blend, then the applied skirt code).
    EXPECT_TRUE(can_undo(s));
  };
  run_gui(opt);
  EXPECT_TRUE(checked);
}
