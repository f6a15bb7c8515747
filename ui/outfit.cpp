// Outfit step logic (no ImGui): the outfit code and its live drape on the posed body.
#include "ui/outfit.h"

#include <cmath>

#include "core/util/error.h"
#include "ui/app_state.h"

namespace pd::ui {

float code_norm(const std::vector<float>& code) {
  double s = 0.0;
  for (float v : code) s += double(v) * v;
  return static_cast<float>(std::sqrt(s));
}

void set_outfit_code(AppState& s, std::vector<float> code) {
  const int d = s.outfit.model.code_dim;
  if (s.outfit.model.status == DrapeModelInfo::Status::Ready && static_cast<int>(code.size()) != d)
    throw_error("outfit code", "expected " + std::to_string(d) + " numbers, got " + std::to_string(code.size()));
  for (float& v : code)
    if (!std::isfinite(v)) v = 0.0f;
  s.outfit.code = std::move(code);
  s.outfit.training_index = -1;
  ++s.outfit.code_version;
}

void random_outfit(AppState& s) {
  const std::shared_ptr<const Draper> d = s.drape_worker.draper();
  if (!d) throw_error("draping model", "none loaded" + (s.outfit.error.empty() ? "" : ": " + s.outfit.error));
  set_outfit_code(s, d->random_code(s.outfit.random_seed++));
}

void select_training_outfit(AppState& s, int index) {
  const auto& codes = s.outfit.model.training_codes;
  if (index < 0 || index >= static_cast<int>(codes.size()))
    throw_error("training outfit", "index " + std::to_string(index) + " out of range 0.." +
                                       std::to_string(static_cast<int>(codes.size()) - 1));
  set_outfit_code(s, codes[index]);
  s.outfit.training_index = index;
}

void reset_outfit(AppState& s) { set_outfit_code(s, std::vector<float>(s.outfit.model.code_dim, 0.0f)); }

namespace {
std::string model_key(const AppState& s) {
  return s.outfit.model_path + "\n" + s.loaded_body_path + (s.outfit.allow_other_body ? "\nany body" : "");
}
}  // namespace

void request_outfit_model(AppState& s, const std::string& model_path) {
  if (!s.body) throw_error("draping model", "no body model loaded yet");
  s.outfit.model_path = model_path;
  s.outfit.model_key = model_key(s);
  s.outfit.error.clear();
  // The body path makes pd::Draper::load check the model was trained for this body.
  s.drape_worker.load_model(model_path, s.outfit.allow_other_body ? std::string() : s.loaded_body_path);
}

bool outfit_settled(const AppState& s) {
  return s.outfit.model.status != DrapeModelInfo::Status::Loading && !s.drape_worker.busy() &&
         s.drape_worker.model_info().generation() == s.outfit.model_generation &&
         s.drape_worker.results().generation() == s.outfit.result_generation;
}

void update_outfit(AppState& s) {
  OutfitState& o = s.outfit;
  // A (new) body: the model must match it, so (re)load for it.
  if (s.body && o.model_key != model_key(s)) request_outfit_model(s, o.model_path);

  DrapeModelInfo info;
  if (s.drape_worker.model_info().take_if_newer(o.model_generation, info)) {
    o.model = std::move(info);
    if (o.model.status == DrapeModelInfo::Status::Failed) {
      o.error = o.model.error;
      s.steps[Step::Outfit] = StepState::NotStarted;
    } else if (o.model.status == DrapeModelInfo::Status::Ready) {
      o.error.clear();
      if (static_cast<int>(o.code.size()) != o.model.code_dim) {
        // No (usable) saved code: start from the first training outfit, else the origin.
        if (!o.model.training_codes.empty()) {
          o.code = o.model.training_codes[0];
          o.training_index = 0;
        } else {
          o.code.assign(o.model.code_dim, 0.0f);
        }
      }
      ++o.code_version;  // drape with the new network
    }
  }

  DrapeResult r;
  if (s.drape_worker.results().take_if_newer(o.result_generation, r)) {
    o.last_drape_ms = r.ms;
    if (!r.error.empty()) {
      o.error = "drape failed: " + r.error;
    } else {
      o.points = std::move(r.points);
      ++o.points_version;
      if (o.error.rfind("drape failed", 0) == 0) o.error.clear();
      s.steps[Step::Outfit] = StepState::Done;
    }
  }
  o.drapes_per_s = s.drape_worker.drapes_per_second(1.0);
  const double sus = s.drape_worker.sustained_ms();
  o.sustained_drapes_per_s = sus > 0 ? 1000.0 / sus : 0.0;

  const bool inputs_changed = o.code_version != o.posted_code_version || s.pose_version != o.posted_pose_version;
  // While a fit runs, its own outfit clouds are shown (ui/fit.cpp): no re-drape meanwhile; nor while
  // the neural render replaces the points (ui/neural_view.h re-drapes its own outfit).
  if (o.model.status == DrapeModelInfo::Status::Ready && s.body && !s.drape_points.empty() && s.view.show_outfit &&
      !neural_active(s) &&
      !fit_running(s) && inputs_changed && static_cast<int>(o.code.size()) == o.model.code_dim) {
    o.posted_code_version = o.code_version;
    o.posted_pose_version = s.pose_version;
    o.last_request = s.drape_worker.request(o.code, s.drape_points,
                                            {s.params.pose[0], s.params.pose[1], s.params.pose[2]});
  }
}

}  // namespace pd::ui
