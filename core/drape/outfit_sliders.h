// Semantic sliders: directions in the outfit-code space along which one template parameter of
// the generated garments ("length", "flare_deg", "looseness", "sleeve_length", ...) grows,
// regressed on the draping model's trained GLO codes, one linear model per outfit class.
// A slider moves a code by amount * direction, then back into the unit ball; amount 1 changes
// the regressed parameter by half its sampled range. Torch-free (ui/ uses it).
// File format (docs/FORMATS.md): JSON, "version": 1, the fingerprint of the codes it was fitted
// to, one record per (slider, class).
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pd {

// The named sliders, in display order: "longer", "wider", "looser", "longer sleeves".
const std::vector<std::string>& outfit_slider_names();

struct OutfitSlider {
  std::string name;              // one of outfit_slider_names()
  std::string outfit_class;      // "skirt", "top+trousers", ...
  std::string parameter;         // "<piece type>.<key>", e.g. "skirt.length"
  double per_unit = 0;           // parameter change per unit slider (half its sampled range)
  double r2 = 0;                 // R^2 of the linear model over the class's training codes
  double r2_heldout = 0;         // R^2 on every 5th code, left out of a second fit
  int samples = 0;               // training outfits of the class
  std::vector<float> direction;  // code change per unit slider (code_dim values)
};

struct OutfitSliders {
  std::string codes_fingerprint;  // outfit_codes_fingerprint() of the model's codes
  int code_dim = 0;
  std::vector<OutfitSlider> sliders;
  // The class's slider called `name`, or nullptr when the class has no such parameter.
  const OutfitSlider* find(const std::string& name, const std::string& outfit_class) const;
};

// Stable fingerprint of a model's training codes (K codes of code_dim floats, row-major).
std::string outfit_codes_fingerprint(const std::vector<float>& codes);

// Fits the sliders. codes: K*code_dim (the model's training codes, row-major); classes[i] and
// params[i]: outfit i's class and template parameters ({"pieces": [{"type": ..., <key>: value}]},
// as GarmentGenerator::outfit_params gives them); garment_config: the generator's config (its
// "pieces" ranges give per_unit). Classes with fewer than `min_samples` outfits get no slider, nor
// a parameter the codes do not predict (held-out R^2 below `min_r2_heldout`: the network did not
// learn it as a direction). pd::Error when the sizes disagree.
OutfitSliders fit_outfit_sliders(const std::vector<float>& codes, int code_dim, const std::vector<std::string>& classes,
                                 const std::vector<nlohmann::json>& params, const nlohmann::json& garment_config,
                                 int min_samples = 20, double min_r2_heldout = 0.3, double ridge = 1e-3);

// `code` scaled into the unit ball (|z| <= 1): the torch-free twin of the network's
// project_to_unit_ball (core/drape/network.h), for single codes on the UI and wardrobe side.
std::vector<float> project_to_unit_ball(std::vector<float> code);

// code + amount * slider.direction, projected into the unit ball (|z| <= 1).
std::vector<float> apply_outfit_slider(const std::vector<float>& code, const OutfitSlider& slider, double amount);

// The class of the k nearest training codes (majority; ties to the nearest): what a fitted or
// blended code is closest to. codes: K*code_dim, classes: K.
std::string nearest_outfit_class(const std::vector<float>& codes, const std::vector<std::string>& classes,
                                 const std::vector<float>& code, int k = 5);

nlohmann::json outfit_sliders_to_json(const OutfitSliders& sliders);
OutfitSliders outfit_sliders_from_json(const nlohmann::json& j, const std::string& where);
void save_outfit_sliders(const std::string& path, const OutfitSliders& sliders);  // atomic
// pd::Error naming the file for a malformed file; when `codes_fingerprint` is given, also when
// the file was fitted to other codes (another draping model).
OutfitSliders load_outfit_sliders(const std::string& path, const std::string& codes_fingerprint = "");

// assets/models/outfit_sliders.json (fitted to the shipped draping model).
std::string default_outfit_sliders_path();

}  // namespace pd
