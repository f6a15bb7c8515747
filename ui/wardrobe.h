// The Outfit step's semantic sliders ("longer", "wider", "looser", "longer sleeves":
// core/drape/outfit_sliders.h) and its wardrobe (outfits kept as assets: core/fit/wardrobe.h).
// Logic only, no ImGui (ui/panel_wardrobe.cpp draws it).
#pragma once
#include <map>
#include <string>
#include <vector>

#include "core/drape/outfit_sliders.h"
#include "core/fit/wardrobe.h"

namespace pd::ui {

struct AppState;

struct SemanticSliderState {
  // The sliders move the code away from `base`: code = base + sum(amount_i * direction_i),
  // projected into the unit ball. Any other code change (the z sliders, a training outfit, the
  // wardrobe) makes that code the new base with every amount 0.
  std::vector<float> base;
  std::map<std::string, float> amounts;  // by slider name
  unsigned long applied_code_version = ~0ul;
  std::string outfit_class;              // nearest training class of `base`
  OutfitSliders sliders;
  std::string loaded_for;                // codes fingerprint the sliders were loaded for
  std::string error;                     // why there are none (no file, another model)
};

struct WardrobeState {
  std::string folder;                    // persisted; "" = default_wardrobe_path()
  std::vector<WardrobeItem> items;
  bool listed = false;
  int selected = -1;                     // item applied / first of a blend or combination
  int other = -1;                        // second item of a blend or combination
  float blend_t = 0.5f;
  std::string new_name = "my outfit";
  std::string status;                    // last action's result, shown under the list
  bool combined_shown = false;           // the viewport shows a top + bottom combination
};

// Semantic sliders: loads the sliders for the loaded model on first use (or after a model
// change); the names available for the current outfit's class, in display order.
std::vector<const OutfitSlider*> available_outfit_sliders(AppState& s);
// Sets one slider's amount (-1..1) and re-drapes; pd::Error without a model or that slider.
void set_semantic_slider(AppState& s, const std::string& name, float amount);
float semantic_slider_amount(const AppState& s, const std::string& name);

std::string wardrobe_folder(const AppState& s);
void refresh_wardrobe(AppState& s);
// Keeps the current outfit code (and its thumbnail) as `name`.
void save_outfit_to_wardrobe(AppState& s, const std::string& name);
void apply_wardrobe_item(AppState& s, int index);   // its code becomes the outfit code
void remove_wardrobe_item_at(AppState& s, int index);
// Outfit code = blend of items `selected` and `other` at blend_t (live while dragging).
void blend_wardrobe_items(AppState& s, float t);
// Shows the top of `selected` with the bottom of `other` on the posed body (both draped now);
// shown until the pose or the code changes.
void combine_wardrobe_items(AppState& s);

}  // namespace pd::ui
