// Fit logic (no ImGui): pd::run_fit (core/fit/fit_pipeline.h) as a pd::Job. The body fit's
// and the outfit fit's states arrive through Snapshots and are shown as they come: the
// posed body follows the body fit, the outfit points follow every outfit-fit iteration.
#include "ui/fit.h"

#include <filesystem>

#include "core/fit/fit_session.h"
#include "core/fit/video_fit.h"
#include "core/io/session_io.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "ui/app_state.h"

namespace pd::ui {

struct FitChannels {
  Snapshot<BodyFitState> body;
  Snapshot<OutfitFitState> outfit;
  unsigned long body_seen = 0, outfit_seen = 0;
};

bool fit_running(const AppState& s) { return s.fit.job.running(); }

namespace {

// A fit job (photo or video) about to start: fresh channels and plots, the steps running.
void begin_fit_run(AppState& s, const std::string& out) {
  FitRun& f = s.fit;
  f.channels = std::make_shared<FitChannels>();
  f.body_loss.clear();
  f.outfit_loss.clear();
  f.outfit_updates = 0;
  f.update_times.clear();
  f.outfit_updates_per_s = 0.0;
  f.body_stage = f.outfit_iteration = f.outfit_total = 0;
  f.last_out_dir = out;
  f.reported = false;
  s.steps[Step::Body] = StepState::Running;
  s.steps[Step::Outfit] = StepState::Stale;
}

}  // namespace

void start_fit(AppState& s) {
  FitRun& f = s.fit;
  if (f.job.running()) throw_error("fit", "a fit is already running");
  if (!s.body) throw_error("fit", "no body model loaded yet");
  FitRequest req;
  req.image = f.image.empty() ? asset_path("samples/sample.png") : f.image;
  req.mask = f.mask.empty() ? asset_path("samples/sample_mask.png") : f.mask;
  req.keypoints = f.keypoints.empty() ? asset_path("samples/sample_keypoints.json") : f.keypoints;
  const std::string out = f.out_dir.empty() ? (std::filesystem::path(state_dir()) / "last_fit").string() : f.out_dir;
  // The photo, mask and keypoints as the Input/Mask/Keypoints steps hold them now, in memory;
  // the mask and person edited here are saved with the session (core/fit/fit_session.h).
  const PhotoInputs& ph = s.photo;
  const MaskEdit& me = s.mask_edit;
  const KeypointsEdit& ke = s.keypoints_edit;
  FitInputs given;
  if (!ph.rgb.empty()) {
    req.image = ph.is_video ? ph.source : ph.image_file;
    req.frame = ph.is_video ? ph.frame : 0;
    given.image = ImageU8{ph.width, ph.height, 3, ph.rgb};
    given.image_source.path = req.image;
    if (!me.mask.empty()) {
      given.mask = me.mask;
      given.mask_source.edited = true;
    }
    if (!ke.people.empty()) {
      given.keypoints = ke.people[ke.person];
      given.keypoints_source.edited = true;
    }
  }
  for (const std::string* p : {&req.image, &req.mask, &req.keypoints})
    if (!std::filesystem::exists(*p)) throw_error(*p, "file not found");
  check_session_folder_target(out);  // before the fit, not after it
  req.body_path = s.loaded_body_path;
  req.model_path = s.outfit.model_path;
  req.outfit_config = f.outfit_config;
  begin_fit_run(s, out);
  log_info("fitting ", req.image, " (mask ", given.mask_source.given() ? given.mask_source.describe() : req.mask,
           ", keypoints ", given.keypoints_source.given() ? given.keypoints_source.describe() : req.keypoints, ") -> ", out);
  std::shared_ptr<FitChannels> ch = f.channels;
  f.job.start("fit", [req, given, out, ch](JobContext& ctx) {
    const FitSession session = run_fit(req, load_fit_inputs(req, given), &ctx, &ch->body, &ch->outfit);
    ctx.check_cancelled();
    save_session(out, session);
  });
}

void start_video_fit(AppState& s) {
  FitRun& f = s.fit;
  if (f.job.running()) throw_error("fit", "a fit is already running");
  if (!s.body) throw_error("fit", "no body model loaded yet");
  VideoFitRequest req;
  req.video = f.video;
  req.masks = f.video_masks;
  req.keypoints = f.video_keypoints;
  req.propagate_masks = f.video_propagate;
  if (!f.video_frames.empty()) req.range = parse_frame_range(f.video_frames, "video frames");
  for (const auto& [p, what] : {std::pair<const std::string*, const char*>{&req.video, "the video file or image folder"},
                                {&req.masks, "the folder of cloth masks"},
                                {&req.keypoints, "the folder of OpenPose keypoint files"}}) {
    if (p->empty()) throw_error("fit a video", std::string("choose ") + what);
    if (!std::filesystem::exists(*p)) throw_error(*p, "not found");
  }
  const std::string out = f.out_dir.empty() ? (std::filesystem::path(state_dir()) / "last_video_fit").string() : f.out_dir;
  check_session_folder_target(out);
  req.body_path = s.loaded_body_path;
  req.model_path = s.outfit.model_path;
  req.outfit_config = f.outfit_config;
  begin_fit_run(s, out);
  log_info("fitting the video ", req.video, " -> ", out);
  std::shared_ptr<FitChannels> ch = f.channels;
  f.job.start("fit", [req, out, ch](JobContext& ctx) {
    const FitSession session = run_video_fit(req, &ctx, &ch->body, &ch->outfit);
    ctx.check_cancelled();
    save_session(out, session);
  });
}

void cancel_fit(AppState& s) { s.fit.job.cancel(); }

void update_fit(AppState& s) {
  FitRun& f = s.fit;
  if (!f.channels) return;
  FitChannels& ch = *f.channels;
  BodyFitState b;
  if (ch.body.take_if_newer(ch.body_seen, b)) {
    s.params = b.params;
    s.preset.clear();
    sync_euler_from_params(s);
    s.pose_dirty = true;
    f.body_stage = b.stage;
    f.body_loss.push_back(static_cast<float>(b.loss));
  }
  OutfitFitState o;
  if (ch.outfit.take_if_newer(ch.outfit_seen, o)) {
    if (s.steps[Step::Body] == StepState::Running) s.steps[Step::Body] = StepState::Done;
    s.steps[Step::Outfit] = StepState::Running;
    if (!o.points.empty()) {
      s.outfit.points = std::move(o.points);
      ++s.outfit.points_version;
    }
    if (!o.code.empty()) s.outfit.code = o.code;  // shown on the sliders; no re-drape while fitting
    f.outfit_iteration = o.iteration;
    f.outfit_refining = o.refining;
    f.outfit_total = o.total;
    f.outfit_loss.push_back(static_cast<float>(o.loss));
    ++f.outfit_updates;
    const auto now = std::chrono::steady_clock::now();
    f.update_times.push_back(now);
    while (f.update_times.size() > 2 && std::chrono::duration<double>(now - f.update_times.front()).count() > 2.0)
      f.update_times.pop_front();
    const double span = std::chrono::duration<double>(f.update_times.back() - f.update_times.front()).count();
    f.outfit_updates_per_s = span > 0 ? (f.update_times.size() - 1) / span : 0.0;
  }
  if (f.reported || f.job.running()) return;
  f.reported = true;
  switch (f.job.state()) {
    case Job::State::Done:
      log_info("fit finished in ", f.job.elapsed_s(), " s; session ", f.last_out_dir);
      s.steps[Step::Body] = StepState::Done;
      s.steps[Step::Outfit] = StepState::Done;
      guarded(s, "Opening the fitted session", [&] { open_session(s, f.last_out_dir); });
      break;
    case Job::State::Cancelled:
      log_warning("fit cancelled");
      s.steps[Step::Body] = s.steps[Step::Outfit] = StepState::Stale;
      break;
    case Job::State::Failed:
      s.steps[Step::Body] = s.steps[Step::Outfit] = StepState::NotStarted;
      report_error(s, "Fitting", f.job.error());
      break;
    default: break;
  }
}

}  // namespace pd::ui
