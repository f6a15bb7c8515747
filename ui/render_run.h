// The Render step (ui/render_run.cpp): a still PNG, a turntable or a pose-sequence video of
// the current view at a chosen size, as a pd::Job. The frames come from the viewport's own
// renderer: the worker poses the body and re-drapes the outfit (or renders the neural look,
// when one is on) per frame, the UI thread draws that frame offscreen with the viewport's
// layers (GL is the UI thread's) and hands the pixels back; core/appearance/render_video.h
// writes them (PNG, or MP4 through the one video writer).
#pragma once
#include <condition_variable>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/appearance/render_video.h"
#include "core/body/body.h"
#include "core/util/job.h"

namespace pd::ui {

struct AppState;

// One frame the worker asks the UI thread to draw.
struct RenderFrameRequest {
  int index = 0;
  Camera camera;                    // at the output size
  std::vector<float> body_vertices, body_normals;
  std::vector<float> outfit;        // N*3 draped points (empty: none)
  ImageU8 neural;                   // RGBA neural image at the output size (empty: points mode)
};

// The worker <-> UI thread hand-over of frames (one at a time).
class FrameExchange {
 public:
  // Worker: posts `req` and waits for its picture; JobCancelled when `ctx` is cancelled meanwhile.
  ImageU8 draw(RenderFrameRequest req, JobContext& ctx);
  // UI thread: the request waiting to be drawn, if any (it stays taken until answered).
  bool take(RenderFrameRequest& out);
  void answer(ImageU8 picture);            // the taken request's picture (RGB)
  void fail(const std::string& message);   // the taken request could not be drawn
  bool waiting() const;

 private:
  mutable std::mutex mutex_;
  std::condition_variable done_;
  std::optional<RenderFrameRequest> pending_;
  bool taken_ = false;
  std::optional<ImageU8> picture_;
  std::string error_;
};

struct RenderRun {
  int kind = 0;  // RenderKind: 0 still, 1 turntable, 2 pose sequence
  int width = 1024, height = 1024;
  int frames = 60;
  float fps = 30.0f;
  std::string sequence;  // "" = the sequence loaded in Pose & Shape; else presets "walk,sit" or a pose file
  std::string out = "render.png";
  bool neural = true;    // with a loaded appearance: its neural render (else the points)
  std::string last_summary, last_error;
  bool reported = true;
  std::string pending_summary;
  FrameExchange exchange;  // before the job: the job's thread is joined first
  Job job;
};

// The file name `out` should have for `kind` (.png for a still, .mp4 for a video).
std::string render_path_for_kind(const std::string& out, int kind);
// Starts the render. pd::Error when a render runs, the body is not loaded, the output path or
// size is wrong, or a pose sequence is asked for and none is given or loaded.
void start_render(AppState& s);
// Once per frame: the end of a job (summary, or the error modal).
void update_render(AppState& s);
bool render_running(const AppState& s);

}  // namespace pd::ui
