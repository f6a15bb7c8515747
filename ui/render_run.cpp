// The Render step's logic (see render_run.h).
#include "ui/render_run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/drape/drape.h"
#include "core/util/error.h"
#include "core/util/log.h"
#include "ui/app_state.h"

namespace pd::ui {

// ------------------------------------------------------------------ exchange
ImageU8 FrameExchange::draw(RenderFrameRequest req, JobContext& ctx) {
  std::unique_lock<std::mutex> lock(mutex_);
  pending_ = std::move(req);
  taken_ = false;
  picture_.reset();
  error_.clear();
  while (!picture_ && error_.empty()) {
    if (ctx.cancelled()) {
      pending_.reset();
      taken_ = false;
      throw JobCancelled();
    }
    done_.wait_for(lock, std::chrono::milliseconds(20));
  }
  pending_.reset();
  taken_ = false;
  if (!error_.empty()) throw_error("render", error_);
  ImageU8 out = std::move(*picture_);
  picture_.reset();
  return out;
}

bool FrameExchange::take(RenderFrameRequest& out) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!pending_ || taken_) return false;
  out = *pending_;
  taken_ = true;
  return true;
}

void FrameExchange::answer(ImageU8 picture) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!taken_) return;  // the worker gave up (cancelled) meanwhile
    picture_ = std::move(picture);
  }
  done_.notify_all();
}

void FrameExchange::fail(const std::string& message) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!taken_) return;
    error_ = message.empty() ? "the frame could not be drawn" : message;
  }
  done_.notify_all();
}

bool FrameExchange::waiting() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return pending_ && !taken_;
}

// ------------------------------------------------------------------ the step
std::string render_path_for_kind(const std::string& out, int kind) {
  std::filesystem::path p(out.empty() ? "render" : out);
  const std::string ext = p.extension().string();
  if (kind == 0) {
    if (ext != ".png" && ext != ".jpg") p.replace_extension(".png");
  } else if (!VideoWriter::is_video_path(p.string())) {
    p.replace_extension(".mp4");
  }
  return p.string();
}

void start_render(AppState& s) {
  RenderRun& e = s.render;
  if (e.job.running()) throw_error("render", "a render is already running");
  if (!s.body) throw_error("render", "the body model is not loaded yet");
  if (e.out.empty()) throw_error("render", "choose an output file");
  const RenderKind kind = RenderKind(std::clamp(e.kind, 0, 2));
  if (e.width < 16 || e.height < 16 || e.width > 8192 || e.height > 8192)
    throw_error("render size", "expected 16..8192 pixels");
  if (kind != RenderKind::Still && (e.width % 2 || e.height % 2))
    throw_error("render size", "a video needs an even width and height");
  if (kind != RenderKind::Still && (e.frames < 1 || e.frames > 10000)) throw_error("render frames", "expected 1..10000");
  if (kind != RenderKind::Still && !(e.fps > 0 && e.fps <= 240)) throw_error("render fps", "expected (0, 240]");
  const std::string out = e.out;

  // What every frame shows: a pose, a camera.
  std::vector<BodyParams> poses;
  std::vector<Camera> cameras;
  double fps = e.fps;
  const int W = e.width, H = e.height;
  if (kind == RenderKind::Still) {
    poses = {s.params};
    cameras = {s.camera.pinhole(W, H)};
  } else if (kind == RenderKind::Turntable) {
    for (int i = 0; i < e.frames; ++i) {
      render::OrbitCamera c = s.camera;
      c.yaw_deg = std::fmod(c.yaw_deg + 360.0f * i / e.frames, 360.0f);
      cameras.push_back(c.pinhole(W, H));
      poses.push_back(s.params);
    }
  } else {
    PoseSequence seq;
    if (e.sequence.empty()) {
      if (s.sequence.loaded_path.empty() || s.sequence.sequence.frames.empty())
        throw_error("render", "load a pose sequence in Pose & Shape, or name presets (walk,sit) or a pose file");
      seq = s.sequence.sequence;
      if (int(seq.frames.size()) > e.frames) seq.frames.resize(size_t(e.frames));
    } else {
      seq = render_pose_sequence(e.sequence, e.frames, 0);
    }
    fps = e.fps;
    const BodyParams& first = seq.frames[0];
    for (const BodyParams& f : seq.frames) {
      BodyParams p = f;
      p.betas = s.params.betas;  // the shape sliders' shape
      p.trans = {0.0f, f.trans[1] - first.trans[1], 0.0f};  // in place, as the Pose & Shape playback shows it
      poses.push_back(p);
      cameras.push_back(s.camera.pinhole(W, H));
    }
  }
  const std::shared_ptr<const Body> body = s.body;
  const std::shared_ptr<const NeuralLook> look = e.neural && neural_active(s) ? s.neural.worker.look() : nullptr;
  const std::shared_ptr<const Draper> draper = s.view.show_outfit ? s.drape_worker.draper() : nullptr;
  const std::vector<float> code = s.outfit.code;
  const bool cloth_alpha = s.neural.outfit_only;
  if (!look && draper && int(code.size()) != draper->code_dim()) throw_error("render", "the outfit code does not fit the model");
  e.last_error.clear();
  e.last_summary.clear();
  e.reported = false;
  s.steps[Step::Render] = StepState::Running;
  FrameExchange* ex = &e.exchange;
  e.job.start("render", [&e, ex, out, poses, cameras, fps, body, look, draper, code, cloth_alpha](JobContext& ctx) {
    const auto frame = [&](int i) {
      RenderFrameRequest req;
      req.index = i;
      req.camera = cameras[size_t(i)];
      const PosedBody posed = body->pose(poses[size_t(i)]);
      req.body_vertices = posed.vertices;
      req.body_normals = posed.normals;
      if (look) {
        req.neural = neural_rgba(look->render(poses[size_t(i)], req.camera), cloth_alpha);
      } else if (draper) {
        const auto& p = poses[size_t(i)].pose;
        req.outfit = draper->drape(code, body->drape_points(posed), {p[0], p[1], p[2]});
      }
      return ex->draw(std::move(req), ctx);
    };
    const RenderOutput r = write_render(out, int(poses.size()), fps, frame, &ctx);
    char line[512];
    std::snprintf(line, sizeof line, "%s: %d frame(s) %dx%d, %s%s, %s, %.1f s", r.out.c_str(), r.frames, r.width, r.height,
                  r.codec.c_str(), r.frames > 1 ? (" at " + std::to_string(int(std::lround(r.fps))) + " fps").c_str() : "",
                  look ? "neural" : "points", r.seconds);
    e.pending_summary = line;
  });
}

void update_render(AppState& s) {
  RenderRun& e = s.render;
  if (e.reported || e.job.running()) return;
  e.reported = true;
  switch (e.job.state()) {
    case Job::State::Done:
      e.last_summary = e.pending_summary;
      s.steps[Step::Render] = StepState::Done;
      log_info("rendered ", e.last_summary);
      break;
    case Job::State::Failed:
      e.last_error = e.job.error();
      s.steps[Step::Render] = StepState::NotStarted;
      report_error(s, "Rendering " + e.out, e.last_error);
      break;
    case Job::State::Cancelled:
      e.last_summary = "cancelled (no file written)";
      s.steps[Step::Render] = StepState::NotStarted;
      break;
    default:
      s.steps[Step::Render] = StepState::NotStarted;
      break;
  }
}

bool render_running(const AppState& s) { return s.render.job.running(); }

}  // namespace pd::ui
