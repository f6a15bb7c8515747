// Semantic sliders and the wardrobe in the Outfit step (logic, no ImGui).
#include "ui/wardrobe.h"

#include <cmath>

#include "core/drape/drape.h"
#include "core/util/error.h"
#include "core/util/log.h"
#include "ui/app_state.h"

namespace pd::ui {

namespace {

bool model_ready(const AppState& s) { return s.outfit.model.status == DrapeModelInfo::Status::Ready; }

// The code the sliders start from: the current one when something else changed it.
void sync_semantic_base(AppState& s) {
  SemanticSliderState& sem = s.semantic;
  if (sem.applied_code_version == s.outfit.code_version && !sem.base.empty()) return;
  sem.base = s.outfit.code;
  sem.amounts.clear();
  sem.applied_code_version = s.outfit.code_version;
  const DrapeModelInfo& m = s.outfit.model;
  sem.outfit_class = m.training_codes.empty() || sem.base.empty()
                         ? std::string()
                         : nearest_outfit_class(m.training_codes_flat, m.training_classes, sem.base);
}

void ensure_sliders(AppState& s) {
  SemanticSliderState& sem = s.semantic;
  const DrapeModelInfo& m = s.outfit.model;
  if (!model_ready(s) || m.training_codes.empty()) {
    sem.sliders = {};
    sem.loaded_for.clear();
    sem.error = model_ready(s) ? "the draping model lists no training outfits" : "no draping model loaded";
    return;
  }
  const std::string& fp = m.codes_fingerprint;  // computed once when the model loaded
  if (sem.loaded_for == fp) return;
  sem.loaded_for = fp;
  sem.sliders = {};
  sem.error.clear();
  try {
    // Shipped sliders belong to the shipped model; another model needs its own file beside it.
    const std::string path = s.outfit.model_path.empty() ? default_outfit_sliders_path()
                                                         : s.outfit.model_path + ".sliders.json";
    sem.sliders = load_outfit_sliders(path, fp);
  } catch (const std::exception& e) {
    sem.error = e.what();
  }
  sem.applied_code_version = ~0ul;
}

const WardrobeItem& item_at(const AppState& s, int index, const char* what) {
  if (index < 0 || index >= static_cast<int>(s.wardrobe.items.size()))
    throw_error("wardrobe", std::string("choose ") + what + " first");
  return s.wardrobe.items[index];
}

void check_same_model(const AppState& s, const WardrobeItem& it) {
  const std::string& fp = s.outfit.model.codes_fingerprint;
  if (!it.model_codes.empty() && !s.outfit.model.training_codes.empty() && it.model_codes != fp)
    throw_error("wardrobe outfit '" + it.name + "'",
                "was kept with another draping model (codes " + it.model_codes + ", the loaded model's " + fp + ")");
  if (static_cast<int>(it.code.size()) != s.outfit.model.code_dim)
    throw_error("wardrobe outfit '" + it.name + "'", "has " + std::to_string(it.code.size()) +
                                                        " code numbers; the loaded model uses " +
                                                        std::to_string(s.outfit.model.code_dim));
}

}  // namespace

std::vector<const OutfitSlider*> available_outfit_sliders(AppState& s) {
  ensure_sliders(s);
  std::vector<const OutfitSlider*> out;
  if (s.semantic.sliders.sliders.empty()) return out;
  sync_semantic_base(s);
  for (const auto& name : outfit_slider_names())
    if (const OutfitSlider* sl = s.semantic.sliders.find(name, s.semantic.outfit_class)) out.push_back(sl);
  return out;
}

float semantic_slider_amount(const AppState& s, const std::string& name) {
  const auto it = s.semantic.amounts.find(name);
  return it == s.semantic.amounts.end() ? 0.0f : it->second;
}

void set_semantic_slider(AppState& s, const std::string& name, float amount) {
  if (!std::isfinite(amount)) throw_error("slider '" + name + "'", "amount must be finite");
  ensure_sliders(s);
  sync_semantic_base(s);
  SemanticSliderState& sem = s.semantic;
  if (!sem.sliders.find(name, sem.outfit_class))
    throw_error("slider '" + name + "'", "none for a " + (sem.outfit_class.empty() ? "?" : sem.outfit_class) +
                                             (sem.error.empty() ? "" : " (" + sem.error + ")"));
  sem.amounts[name] = std::clamp(amount, -1.0f, 1.0f);
  std::vector<float> z = sem.base;
  for (const auto& [n, a] : sem.amounts)
    if (const OutfitSlider* sl = sem.sliders.find(n, sem.outfit_class)) z = apply_outfit_slider(z, *sl, a);
  set_outfit_code(s, z);
  sem.applied_code_version = s.outfit.code_version;
}

std::string wardrobe_folder(const AppState& s) {
  return s.wardrobe.folder.empty() ? default_wardrobe_path() : s.wardrobe.folder;
}

void refresh_wardrobe(AppState& s) {
  s.wardrobe.items = list_wardrobe(wardrobe_folder(s));
  s.wardrobe.listed = true;
  if (s.wardrobe.selected >= static_cast<int>(s.wardrobe.items.size())) s.wardrobe.selected = -1;
  if (s.wardrobe.other >= static_cast<int>(s.wardrobe.items.size())) s.wardrobe.other = -1;
}

void save_outfit_to_wardrobe(AppState& s, const std::string& name) {
  const std::shared_ptr<const Draper> d = s.drape_worker.draper();
  if (!d || !model_ready(s)) throw_error("wardrobe", "no draping model loaded");
  if (!s.body) throw_error("wardrobe", "no body model loaded");
  const WardrobeItem it = add_to_wardrobe(wardrobe_folder(s), name, s.outfit.code, *s.body, *d,
                                          s.session.dir.empty() ? std::string("designed") : s.session.dir);
  refresh_wardrobe(s);
  s.wardrobe.status = "kept '" + it.name + "' (" + (it.outfit_class.empty() ? "?" : it.outfit_class) + ")";
  log_info("wardrobe: kept ", it.folder);
}

void apply_wardrobe_item(AppState& s, int index) {
  const WardrobeItem it = item_at(s, index, "an outfit");
  check_same_model(s, it);
  set_outfit_code(s, it.code);
  s.wardrobe.selected = index;
  s.wardrobe.combined_shown = false;
  s.wardrobe.status = "applied '" + it.name + "'";
}

void remove_wardrobe_item_at(AppState& s, int index) {
  const std::string name = item_at(s, index, "an outfit").name;
  remove_wardrobe_item(wardrobe_folder(s), name);
  refresh_wardrobe(s);
  s.wardrobe.status = "removed '" + name + "'";
}

void blend_wardrobe_items(AppState& s, float t) {
  const WardrobeItem& a = item_at(s, s.wardrobe.selected, "the first outfit (A)");
  const WardrobeItem& b = item_at(s, s.wardrobe.other, "the second outfit (B)");
  check_same_model(s, a);
  check_same_model(s, b);
  s.wardrobe.blend_t = std::clamp(t, 0.0f, 1.0f);
  set_outfit_code(s, blend_outfit_codes(a.code, b.code, s.wardrobe.blend_t));
  s.wardrobe.combined_shown = false;
}

void combine_wardrobe_items(AppState& s) {
  const WardrobeItem& a = item_at(s, s.wardrobe.selected, "the top's outfit (A)");
  const WardrobeItem& b = item_at(s, s.wardrobe.other, "the bottom's outfit (B)");
  check_same_model(s, a);
  check_same_model(s, b);
  const std::shared_ptr<const Draper> d = s.drape_worker.draper();
  if (!d || s.drape_points.empty()) throw_error("wardrobe", "no draping model or posed body yet");
  const std::array<float, 3> orient = {s.params.pose[0], s.params.pose[1], s.params.pose[2]};
  const std::vector<float> top = d->drape(a.code, s.drape_points, orient);
  const std::vector<float> bottom = d->drape(b.code, s.drape_points, orient);
  std::vector<float> both = combine_top_and_bottom(top, bottom, s.posed.joints);
  for (float v : both)
    if (!std::isfinite(v)) throw_error("wardrobe", "the draping network produced NaN or infinite points");
  s.outfit.points = std::move(both);
  ++s.outfit.points_version;
  s.wardrobe.combined_shown = true;
  s.wardrobe.status = "top of '" + a.name + "' + bottom of '" + b.name + "' (" +
                      std::to_string(s.outfit.points.size() / 3) + " points; shown until the pose or code changes)";
}

}  // namespace pd::ui
