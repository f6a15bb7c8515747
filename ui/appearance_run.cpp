// The Appearance step's logic (see appearance_run.h).
#include "ui/appearance_run.h"

#include <cstdio>
#include <filesystem>

#include "core/appearance/capture_train.h"
#include "core/util/error.h"
#include "core/util/log.h"
#include "ui/app_state.h"

namespace fs = std::filesystem;

namespace pd::ui {

std::string appearance_session(const AppState& s) {
  const std::string dir = s.appearance.session.empty() ? s.session.dir : s.appearance.session;
  if (dir.empty()) throw_error("appearance", "open or fit a session first (the Input step): the capture is made from it");
  return dir;
}

std::string appearance_out(const AppState& s) {
  if (!s.appearance.out.empty()) return s.appearance.out;
  fs::path dir = fs::path(appearance_session(s)).lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();
  return (dir.parent_path() / (dir.filename().string() + ".appearance.pt")).string();
}

bool appearance_can_resume(AppState& s) {
  std::string out;
  try {
    out = appearance_out(s);
  } catch (const Error&) {
    return false;
  }
  AppearanceRun& a = s.appearance;
  const bool running = a.job.running();
  if (out != a.resume_checked_out || running != a.resume_checked_running) {
    std::error_code ec;
    a.resume_available = fs::exists(out + ".ckpt", ec);
    a.resume_checked_out = out;
    a.resume_checked_running = running;
  }
  return a.resume_available;
}

void start_appearance(AppState& s, bool resume) {
  AppearanceRun& a = s.appearance;
  if (a.job.running()) throw_error("appearance", "a capture is already running");
  if (a.iterations < 1 || a.iterations > 100000) throw_error("appearance iterations", "expected 1..100000");
  if (a.size < 32 || a.size > 1024) throw_error("appearance size", "expected 32..1024 pixels");
  if (a.frames < 1 || a.frames > 1000) throw_error("appearance frames", "expected 1..1000");
  CaptureTrainOptions o;
  o.session = appearance_session(s);
  if (!fs::is_directory(o.session)) throw_error(o.session, "is not a session folder");
  o.out = appearance_out(s);
  o.session_frames = a.frames;
  o.iterations = a.iterations;
  o.size = a.size;
  o.resume = resume;
  o.body_path = s.loaded_body_path;
  o.command = "GUI Appearance step";
  a.previews = std::make_shared<Snapshot<CapturePreview>>();
  o.preview = a.previews.get();
  a.preview_seen = 0;
  if (!resume) {
    a.loss.clear();
    a.ssim.clear();
    a.heldout_ssim = -1;
  }
  a.iteration = 0;
  a.total = a.iterations;
  a.running_out = o.out;
  a.last_error.clear();
  a.last_summary.clear();
  a.reported = false;
  s.steps[Step::Appearance] = StepState::Running;
  auto previews = a.previews;  // kept alive by the job too
  std::string* summary = &a.pending_summary;  // read once the job has ended
  a.job.start("appearance", [o, previews, summary](JobContext& ctx) {
    const CaptureTrainResult r = capture_appearance(o, &ctx);
    char line[512];
    const nlohmann::json last = r.log.empty() ? nlohmann::json::object() : r.log.back();
    std::snprintf(line, sizeof line, "%s: %d iterations, %d of %lld outfit points never seen (filled from neighbours)",
                  o.out.c_str(), last.value("iteration", 0), r.appearance.capture.value("unseen_points", 0),
                  static_cast<long long>(r.appearance.point_descriptors.defined() ? r.appearance.point_descriptors.size(0) : 0));
    *summary = line;
  });
}

void cancel_appearance(AppState& s) { s.appearance.job.cancel(); }

bool appearance_running(const AppState& s) { return s.appearance.job.running(); }

void update_appearance(AppState& s) {
  AppearanceRun& a = s.appearance;
  if (a.previews) {
    CapturePreview p;
    if (a.previews->take_if_newer(a.preview_seen, p)) {
      a.iteration = p.iteration;
      a.total = p.iterations;
      a.loss.push_back(float(p.loss));
      a.ssim.push_back(float(p.ssim));
      if (p.heldout_ssim >= 0) a.heldout_ssim = float(p.heldout_ssim);
      a.render = std::move(p.render);
      a.target = std::move(p.target);
      ++a.preview_version;
    }
  }
  if (a.reported || a.job.running()) return;
  a.reported = true;
  switch (a.job.state()) {
    case Job::State::Done:
      a.last_summary = a.pending_summary;
      s.steps[Step::Appearance] = StepState::Done;
      log_info("appearance captured: ", a.last_summary);
      if (a.open_when_done) guarded(s, "Opening the appearance", [&] { open_appearance(s, a.running_out); });
      break;
    case Job::State::Failed:
      a.last_error = a.job.error();
      a.last_summary.clear();
      s.steps[Step::Appearance] = StepState::NotStarted;
      report_error(s, "Capturing the appearance", a.last_error);
      break;
    case Job::State::Cancelled:
      a.last_summary = "cancelled at iteration " + std::to_string(a.iteration) + " (Resume continues from its checkpoint)";
      s.steps[Step::Appearance] = StepState::Stale;
      break;
    default:
      s.steps[Step::Appearance] = StepState::NotStarted;
      break;
  }
}

}  // namespace pd::ui
