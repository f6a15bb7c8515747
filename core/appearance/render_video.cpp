// Renders of an outfit to files (see render_video.h).
#include "core/appearance/render_video.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <sstream>

#include "core/util/error.h"

namespace fs = std::filesystem;

namespace pd {

const char* render_kind_name(RenderKind k) {
  switch (k) {
    case RenderKind::Still: return "still";
    case RenderKind::Turntable: return "turntable";
    case RenderKind::Sequence: return "sequence";
  }
  return "?";
}

namespace {
std::string lower_ext(const std::string& p) {
  std::string e = fs::path(p).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}
}  // namespace

RenderOutput write_render(const std::string& out, int frames, double fps, const std::function<ImageU8(int)>& frame,
                          JobContext* ctx) {
  const auto t0 = std::chrono::steady_clock::now();
  if (out.empty()) throw_error("render", "no output file given");
  if (frames < 1 || frames > 100000) throw_error(out, "frames must be 1..100000");
  const std::string ext = lower_ext(out);
  const bool video = VideoWriter::is_video_path(out);
  const bool image = ext == ".png" || ext == ".jpg" || ext == ".jpeg";
  if (!video && !image) throw_error(out, "output must end in .png or .jpg (a still) or .mp4 or .avi (a video)");
  if (image && frames != 1)
    throw_error(out, std::to_string(frames) + " frames cannot go into an image file: write a .mp4 (or .avi)");
  RenderOutput r;
  r.out = out;
  r.fps = fps;
  std::unique_ptr<VideoWriter> writer;
  for (int i = 0; i < frames; ++i) {
    if (ctx) ctx->check_cancelled();
    ImageU8 f = frame(i);
    if (f.empty()) throw_error(out, "frame " + std::to_string(i) + " came out empty");
    if (i == 0) {
      r.width = f.width;
      r.height = f.height;
    } else if (f.width != r.width || f.height != r.height) {
      throw_error(out, "frame " + std::to_string(i) + " is " + std::to_string(f.width) + "x" + std::to_string(f.height) +
                           ", frame 0 " + std::to_string(r.width) + "x" + std::to_string(r.height));
    }
    if (image) {
      if (ctx) ctx->check_cancelled();
      save_image(out, f);
      r.codec = ext.substr(1);
    } else {
      if (!writer) {
        writer = std::make_unique<VideoWriter>(out, f.width, f.height, fps);
        r.codec = writer->codec();
      }
      writer->write(f);
    }
    r.frames = i + 1;
    if (ctx) ctx->report(i + 1, frames, 0.0, "frame " + std::to_string(i + 1) + " of " + std::to_string(frames));
  }
  if (writer) {
    if (ctx) ctx->check_cancelled();
    writer->finish();
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

PoseSequence render_pose_sequence(const std::string& spec, int frames, double fps) {
  if (spec.empty()) throw_error("pose sequence", "expected a pose-sequence file or preset names (e.g. walk,sit)");
  const std::string ext = lower_ext(spec);
  std::error_code ec;
  if (ext == ".npz" || ext == ".json" || fs::exists(spec, ec)) {
    PoseSequence s = load_pose_sequence(spec);
    if (frames > 0 && int(s.frames.size()) > frames) s.frames.resize(size_t(frames));
    if (fps > 0) s.fps = fps;
    return s;
  }
  std::vector<std::string> names;
  std::stringstream ss(spec);
  for (std::string n; std::getline(ss, n, ',');) {
    n.erase(0, n.find_first_not_of(" \t"));
    n.erase(n.find_last_not_of(" \t") + 1);
    if (!n.empty()) names.push_back(n);
  }
  const std::vector<std::string> known = pose_preset_names();
  for (const std::string& n : names)
    if (std::find(known.begin(), known.end(), n) == known.end()) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      throw_error("pose sequence '" + spec + "'", "'" + n + "' is neither a file nor a pose preset (" + list + ")");
    }
  if (names.empty()) throw_error("pose sequence '" + spec + "'", "expected a pose-sequence file or preset names");
  return pose_sequence_preset(names, std::max(frames, 1), fps > 0 ? fps : 30.0);
}

void Bounds::add(const std::vector<float>& xyz) {
  for (size_t i = 0; i + 2 < xyz.size(); i += 3)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], double(xyz[i + k]));
      hi[k] = std::max(hi[k], double(xyz[i + k]));
    }
}

Camera framing_camera(const Bounds& b, int width, int height, double yaw_deg, double elevation_deg) {
  if (b.empty()) throw_error("render camera", "nothing to frame");
  const std::array<double, 3> centre{0.5 * (b.lo[0] + b.hi[0]), 0.5 * (b.lo[1] + b.hi[1]), 0.5 * (b.lo[2] + b.hi[2])};
  const double extent = std::max({b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]});
  return Camera::orbit_view(width, height, centre, extent, yaw_deg, elevation_deg);
}

}  // namespace pd
