// Body step logic (no ImGui): the body model loaded off the UI thread, re-posed when the pose changed.
#include "ui/body.h"

#include "core/fit/body_params_check.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "render/body_view.h"
#include "ui/app_state.h"

namespace pd::ui {

void request_body(AppState& s, const std::string& path) {
  if (s.body_job.running()) throw_error("load body", "a body is already being loaded");
  const std::string file = path.empty() ? asset_path("body/default.npz") : path;  // = pd::default_body_path()
  s.steps[Step::Body] = StepState::Running;
  log_info("loading body model ", file);
  Snapshot<std::shared_ptr<const Body>>* slot = &s.body_slot;
  s.body_job_reported = false;
  s.body_job.start("load body", [file, slot](JobContext&) {
    auto body = std::make_shared<const Body>(file);
    slot->publish(body);
  });
  s.body_path = path;
}

void update_body(AppState& s) {
  std::shared_ptr<const Body> fresh;
  if (s.body_slot.take_if_newer(s.body_generation, fresh) && fresh) {
    s.body = fresh;
    s.loaded_body_path = s.body->path();
    s.drape_parts = render::drape_point_parts(*s.body);
    s.pose_dirty = true;
    s.frame_camera = true;
    s.steps[Step::Body] = StepState::Done;
    s.steps[Step::PoseShape] = StepState::Done;
    log_info("body model ", s.loaded_body_path, ": ", s.body->num_vertices(), " vertices, ",
             s.body->faces().size() / 3, " faces, ", s.body->num_betas(), " betas");
  }
  if (!s.body_job_reported && s.body_job.state() == Job::State::Failed) {
    s.body_job_reported = true;
    s.steps[Step::Body] = s.body ? StepState::Done : StepState::NotStarted;
    report_error(s, "Loading the body model", s.body_job.error());
  } else if (!s.body_job_reported && s.body_job.state() == Job::State::Done) {
    s.body_job_reported = true;
  }
  if (s.body && s.pose_dirty) {
    // A typed-in shape (Ctrl+click on a slider), a pose file or a state file may hold NaN/inf or
    // values no body has: clamped with a message, never posed into NaN vertices.
    if (const std::string changed = clamp_body_params(s.params); !changed.empty())
      log_warning("body parameters out of range, clamped: ", changed);
    s.posed = s.body->pose(s.params);
    s.drape_points = s.body->drape_points(s.posed);
    s.pose_dirty = false;
    ++s.pose_version;
  }
}

}  // namespace pd::ui
