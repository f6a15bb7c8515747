// Renders of an outfit to files (torch-free): a still PNG, a turntable or a pose-sequence
// video, frame by frame from any frame source (the neural render of an appearance, the
// session's draped points over the shaded body, the GUI's viewport renderer) as a pd::Job
// with progress and cancel. Videos go through the one video writer (core/io/image.h).
#pragma once
#include <array>
#include <functional>
#include <string>
#include <vector>

#include "core/body/pose_sequence.h"
#include "core/geom/camera.h"
#include "core/io/image.h"
#include "core/util/job.h"

namespace pd {

enum class RenderKind { Still, Turntable, Sequence };
const char* render_kind_name(RenderKind kind);  // "still", "turntable", "sequence"

struct RenderOutput {
  std::string out, codec;  // codec: "png" or the video fourcc
  int frames = 0, width = 0, height = 0;
  double fps = 0, seconds = 0;
};

// Writes `frames` frames made by `frame(i)` (i = 0..frames-1, all of one size) to `out`: a .png
// (one frame; .jpg too) or a .mp4/.avi video at `fps`. Progress after every frame; a cancel
// (JobCancelled) or an error leaves no file and `out` as it was. pd::Error naming `out` for
// another extension, several frames into an image file, frames of different sizes.
RenderOutput write_render(const std::string& out, int frames, double fps, const std::function<ImageU8(int)>& frame,
                          JobContext* ctx = nullptr);

// The body parameters of a pose-sequence render. `spec`: a pose-sequence file (.npz or .json,
// pd::load_pose_sequence; its first `frames` frames when frames > 0, at its own fps unless
// fps > 0) or preset names separated by commas (a loop of `frames` frames through them,
// pd::pose_preset_names; fps 30 unless given). pd::Error naming the spec otherwise.
PoseSequence render_pose_sequence(const std::string& spec, int frames, double fps = 0);

// Axis-aligned bounds {lo, hi} of V*3 points, grown by `more` (several frames' bodies).
struct Bounds {
  std::array<double, 3> lo{1e30, 1e30, 1e30}, hi{-1e30, -1e30, -1e30};
  void add(const std::vector<float>& xyz);
  bool empty() const { return lo[0] > hi[0]; }
};
// A camera framing `b` from `yaw_deg` about +Y and `elevation_deg` (Camera::orbit_view, 85% fill).
Camera framing_camera(const Bounds& b, int width, int height, double yaw_deg, double elevation_deg = 0.0);

}  // namespace pd
