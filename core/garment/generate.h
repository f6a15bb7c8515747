// make-garments: the synthetic garment dataset. Per outfit (seeded from the
// dataset seed, the split and the outfit index): body shape (betas), outfit
// class and template parameters, rest mesh around the T-posed body, XPBD
// settle in rest pose, then a pose sequence: each keyframe is reached through
// an interpolated transition (from the previous keyframe, or with
// schedule.history = "rest" from the rest-settled state), re-settled, and
// recorded (body parameters, garment vertices, 8192 surface points).
// Settings: assets/configs/garments.json.
#pragma once
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/garment/cloth_sim.h"
#include "core/garment/dataset_io.h"

namespace pd {

class JobContext;
class Body;

struct MakeGarmentsOptions {
  std::string out;                // dataset folder
  int outfits = 10;
  int poses = 12;                 // samples per outfit
  uint64_t seed = 0;
  std::string split = "train";    // train | val | holdout
  std::string config_path;        // empty: assets/configs/garments.json
  std::string body_path;          // empty: the default body
  int threads = 0;                // outfits simulated in parallel (0 = runtime threads)
  bool resume = false;            // keep complete outfit folders already in `out`
  std::string only_class;         // restrict to one class (tests, debugging)
};

// Effective seed of a split: the same seed gives different data per split.
uint64_t split_seed(uint64_t seed, const std::string& split);

// Everything one outfit needs; shared (read-only) by worker threads.
struct GarmentGenerator {
  GarmentGenerator(const std::string& config_path, const std::string& body_path);
  ~GarmentGenerator();
  nlohmann::json config;
  ClothParams sim;
  std::unique_ptr<Body> body;
  std::string body_name;  // "default" or the file
  // Generates outfit `index` (id = 5-digit index) with `poses` samples. `pose_override`
  // (tests): when not empty, its poses replace the sequence's keyframes (one per sample).
  OutfitData generate(uint64_t effective_seed, int index, int poses, const std::string& only_class = {},
                      const std::string& only_sequence = {},
                      const std::vector<std::array<float, 72>>& pose_override = {}) const;
  // The template parameters generate() records for outfit `index` (its params_json without
  // "sequence"; with "class", "pieces" and "betas"), drawn without simulating: cheap (no
  // cloth simulation). Differs from generate() only for an outfit whose simulation failed and
  // was redrawn (make-garments logs those).
  nlohmann::json outfit_params(uint64_t effective_seed, int index, const std::string& only_class = {}) const;
  ClothParams sim_params() const { return sim; }
};

// Runs the whole dataset; reports progress per pose sample.
void make_garments(const MakeGarmentsOptions& options, JobContext* ctx = nullptr);

// Throughput: settled pose samples per second on one core for an outfit of
// about `vertices` vertices (class `outfit_class`): runs the generator with 1
// and 1 + samples poses and reports the per-sample difference and the full cost.
nlohmann::json bench_garments(const std::string& outfit_class, int vertices, int samples,
                              const std::string& config_path = {}, const std::string& body_path = {});

ClothParams cloth_params_from_json(const nlohmann::json& sim);

}  // namespace pd
