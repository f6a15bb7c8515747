// `pointdrape make-sliders` and `pointdrape eval-sliders`: the semantic outfit sliders
// (core/drape/outfit_sliders.h) fitted to a draping model's training codes, and measured on
// the draped clouds: how much each slider changes the garment feature it names, and how
// little it changes the others.
#pragma once
#include <string>

#include <nlohmann/json.hpp>

namespace pd {

class JobContext;

struct MakeSlidersOptions {
  std::string model;            // empty: the shipped draping model
  std::string garment_config;   // the generator config the training set was made with (empty: shipped)
  std::string body;             // empty: the default body
  uint64_t seed = 0;            // make-garments --seed of the training set
  std::string split = "train";  // make-garments --split of the training set
  std::string data;             // the training set's folder: its outfits' recorded parameters, not regenerated ones
  std::string out;              // sliders JSON
  int min_samples = 20;
  double min_r2_heldout = 0.3;  // parameters the codes predict less well get no slider
  int validate_codes = 12;      // even-half codes per class the fitted sliders are draped on
  double validate_amount = 0.5; // at -amount and +amount
};

// Regenerates every training outfit's template parameters (no simulation; or reads them from the
// training set's outfit.json files when `data` is given: a set grown with `make-garments --resume
// --class` or another config), checks that their
// classes are the model's (pd::Error when more than 1% differ: another seed or config), fits the
// sliders, keeps those that - draped on the even half of each class's codes - move the feature
// they name more than any other feature of the class (eval_outfit_sliders' measure), and writes
// them. Returns a summary: the kept sliders' measures, the dropped ones, the class agreement.
nlohmann::json make_outfit_sliders(const MakeSlidersOptions& opt, JobContext* ctx = nullptr);

// The template parameters outfit `id` of the dataset folder `data` was made with, as
// GarmentGenerator::outfit_params gives them (its outfit.json "params" without "sequence", with
// "class").
nlohmann::json recorded_outfit_params(const std::string& data, const std::string& id);

struct EvalSlidersOptions {
  std::string model;    // empty: shipped
  std::string sliders;  // empty: shipped (assets/models/outfit_sliders.json)
  std::string body;     // empty: the default body
  int codes_per_class = 12;  // training codes of each class the sliders are applied to
  double amount = 0.5;       // each code is draped at -amount, 0 and +amount
  std::string only_class;    // restrict to one class (tests)
  int half = 1;              // codes of each class measured: 1 = the odd half (make-sliders kept the
                             // sliders on the even half), 0 = the even half
  std::string garment_config;  // which features a class has (empty: the shipped garments.json)
};

// Garment features of a draped cloud on the rest-posed (T-pose) body, metres:
//   length     = -(5th percentile of the points' height)   (a longer garment reaches lower)
//   hem_width  = mean distance to the body of the points within 5 cm above that height
//   looseness  = median distance of all points to the body
//   sleeves    = 98th percentile of |x| (the arms lie along +-X)
// Each slider is measured on the feature it names ("longer" -> length, "wider" -> hem_width,
// "looser" -> looseness, "longer sleeves" -> sleeves). Per slider and class: the change of each
// feature from -amount to +amount, in units of that feature's spread (std) over the measured
// codes at amount 0; "selectivity" = own change / largest |change| of the class's other features
// (those whose parameters the class has: a skirt has no sleeves).
nlohmann::json eval_outfit_sliders(const EvalSlidersOptions& opt, JobContext* ctx = nullptr);

}  // namespace pd
