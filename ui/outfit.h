// The Outfit step (ui/outfit.cpp): the outfit code and its live drape on the posed body. The
// outfit is re-draped on the DrapeWorker whenever the code or the posed body changed (latest
// request wins).
#pragma once
#include <string>
#include <vector>

#include "ui/drape_worker.h"

namespace pd::ui {

struct AppState;

struct OutfitState {
  // persisted
  std::vector<float> code;  // the outfit code as the sliders show it (the network projects it into the unit ball)
  std::string model_path;   // "" = the shipped model (assets/models/drape_default.pt)
  unsigned long random_seed = 1;  // next "Random outfit" seed
  // runtime
  bool allow_other_body = false;  // load without the body-fingerprint check (the user chose "use it anyway")
  int training_index = -1;        // training outfit the code came from (-1: edited / random)
  unsigned long code_version = 0; // incremented on every code change (set_outfit_code)
  DrapeModelInfo model;           // facts of the loaded (or failed) model
  std::string model_key;          // model_path + body it was requested for
  unsigned long model_generation = 0, result_generation = 0;
  unsigned long posted_code_version = ~0ul, posted_pose_version = ~0ul;
  unsigned long last_request = 0;  // id of the last request sent
  std::vector<float> points;      // the latest drape (N*3); the fitted session cloud before the first one
  unsigned long points_version = 0;
  double last_drape_ms = 0.0;     // wall time of the last drape
  double drapes_per_s = 0.0;      // drapes finished in the last second
  double sustained_drapes_per_s = 0.0;  // back-to-back rate (what a moving slider gets)
  std::string error;              // last model/drape error, shown in the panel
};

void set_outfit_code(AppState& s, std::vector<float> code);  // marks it for a re-drape
void random_outfit(AppState& s);             // Draper::random_code(seed), seed incremented
void select_training_outfit(AppState& s, int index);  // a training outfit's GLO code
void reset_outfit(AppState& s);              // all code numbers 0
// Loads another draping model ("" = shipped) for the current body on the worker.
void request_outfit_model(AppState& s, const std::string& model_path);
// Once per frame: takes model/drape results, posts a drape when the inputs changed.
void update_outfit(AppState& s);
// No model load or drape pending or running (frames mode waits for this before counting).
bool outfit_settled(const AppState& s);
// Length of the code after the network's projection into the unit ball, and before it.
float code_norm(const std::vector<float>& code);

}  // namespace pd::ui
