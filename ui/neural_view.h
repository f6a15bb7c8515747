// Live neural render in the viewport (ui/neural_view.cpp): the captured outfit of an
// appearance file (core/appearance/neural_look.h, torch-free) rendered at the viewport
// camera on the Pose & Shape step's pose and shape, drawn over the shaded body through the
// scene's neural image layer. Two worker threads (pd::LatestWorker), a pipeline: one poses
// the body and drapes the outfit, the other rasterises and runs the renderer, so the next pose
// drapes while the last one renders. In each the latest request replaces a waiting one, and
// results come through Snapshots. The render size
// adapts to hold the rate while the pose or the view moves, and a full-size render follows
// once they stop.
#pragma once
#include <array>
#include <memory>
#include <mutex>
#include <string>

#include "core/appearance/neural_look.h"
#include "core/util/job.h"
#include "core/util/latest_worker.h"

namespace pd::ui {

struct AppState;

struct NeuralLookInfo {
  enum class Status { None, Loading, Ready, Failed };
  Status status = Status::None;
  std::string path, body_path;
  std::string error;  // Failed: the pd::Error message (names the file)
  bool has_points = false;
  std::array<float, 10> betas{};
};

struct NeuralResult {
  unsigned long request_id = 0;
  ImageU8 rgba;        // the neural image with the chosen mask as alpha (empty on error)
  Camera camera;       // the camera it was rendered through (its size = the render size)
  bool full = false;   // the sharp render after the view stopped moving
  double ms = 0, drape_ms = 0, render_ms = 0;
  std::string error;
};

class NeuralWorker {
 public:
  NeuralWorker() = default;
  // Destruction stops and joins the thread (an unfinished render completes first).
  NeuralWorker(const NeuralWorker&) = delete;
  NeuralWorker& operator=(const NeuralWorker&) = delete;

  void load(const std::string& appearance_path, const std::string& body_path);
  // Renders `params` through `camera`; replaces a request still waiting at the drape stage.
  // Returns its id (from 1).
  unsigned long request(const BodyParams& params, const Camera& camera, bool cloth_alpha, bool full);
  // True when a request would start at once and not wait behind another: the drape stage is
  // idle and nothing waits for the render stage (which may still be rendering the last one).
  bool accepts() const;

  const Snapshot<NeuralResult>& results() const { return results_; }
  const Snapshot<NeuralLookInfo>& info() const { return info_; }
  std::shared_ptr<const NeuralLook> look() const;  // nullptr before a successful load
  bool busy() const;  // a load, drape or render is waiting or running
  unsigned long completed() const;   // renders finished (failed ones included)
  unsigned long superseded() const;  // requests replaced before they were draped or rendered
  double renders_per_second(double window_s = 1.0) const;

 private:
  mutable std::mutex mutex_;  // guards look_
  std::shared_ptr<const NeuralLook> look_;
  Snapshot<NeuralResult> results_;
  Snapshot<NeuralLookInfo> info_;
  // Last, in this order: the drape stage posts to the render stage, so it stops first.
  LatestWorker render_;  // rasteriser + renderer
  LatestWorker drape_;   // loads, posing and draping
};

// The adaptive render size (torch-, GL- and ImGui-free). While the pose or view moves a
// render's render stage gets `budget_ms` (the drape of the next pose overlaps it, so the
// worker keeps >= 1000 / budget_ms renders per second while a drape takes less);
// the long side follows the measured cost (about proportional to the pixel count) between
// `min_side` and `max_side`, in steps of 16 pixels; once nothing moved for `settle_s` one
// sharp render at the viewport's size (up to `full_max_side`) follows.
struct NeuralResolution {
  double budget_ms = 55.0;
  int min_side = 128, max_side = 512, full_max_side = 1024;
  double settle_s = 0.35;
  int side = 256;                 // current interactive long side
  void observe(int long_side, double render_ms);  // a finished interactive render's render stage
};

struct NeuralView {
  std::string appearance_path;  // the file field
  bool enabled = true;          // neural render on (else the outfit points) once a look is loaded
  bool outfit_only = true;      // alpha = the cloth mask (outfit over the shaded body); else the whole person
  bool use_captured_shape = false;  // load: set the shape sliders to the captured body's betas
  bool pipelined = true;  // a new pose drapes while the last renders (false: one request through both stages at a time)
  NeuralResolution resolution;
  NeuralLookInfo info;
  unsigned long info_generation = 0, result_generation = 0;
  // What was last requested and when the pose / view last changed.
  uint64_t requested_key = 0, last_key = 0;
  bool requested_full = false;
  double changed_at_s = -1e9;
  unsigned long last_request = 0;
  // The latest image (shown through render::Scene::neural).
  ImageU8 image;
  Camera image_camera;
  unsigned long image_version = 0;
  bool image_full = false;
  double last_ms = 0, last_render_ms = 0, last_drape_ms = 0, rate = 0;
  std::string error;
  NeuralWorker worker;  // last: its thread stops first
};

// Loads an appearance file on the worker (pd::Error for an empty path).
void open_appearance(AppState& s, const std::string& path);
bool neural_active(const AppState& s);  // a look is loaded and the neural render is on
// Once per frame (Viewport::sync): takes the worker's results and posts a render when the pose,
// shape or `view` (the viewport camera at window size) changed, or a sharp one once they settled.
void update_neural(AppState& s, const Camera& view, double now_s);
// The request's camera: `view` scaled so its long side is `long_side` pixels.
Camera neural_camera(const Camera& view, int long_side);
// "neural 17.2/s, 256x160 (sharp 1024x640)" - the status line of the View panel.
std::string neural_status(const AppState& s);

}  // namespace pd::ui
