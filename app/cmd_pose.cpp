// Subcommand: pose-sequence (convert an AMASS .npz or a pose-sequence JSON to the app's JSON,
// subsampled; or make a looping sequence from pose presets).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>

#include "app/commands.h"
#include "core/body/pose_sequence.h"
#include "core/util/error.h"

namespace pd::app {

void add_pose_commands(Commands& c) {
  struct Opts {
    std::string in, out;
    std::vector<std::string> presets;
    int stride = 1, frames = 120;
    double fps = 30;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* s = c.root.add_subcommand(
      "pose-sequence", "Write a pose sequence as the app's JSON: from an SMPL-style .npz (AMASS) or JSON, or from presets");
  s->add_option("--in", o->in, "Pose sequence to read: .npz (poses, trans, betas, mocap_framerate) or JSON");
  s->add_option("--presets", o->presets, "Instead of --in: a loop through these pose presets (e.g. walk,squat)")
      ->delimiter(',');
  s->add_option("--frames", o->frames, "With --presets: frames in the loop")->check(CLI::Range(1, 100000));
  s->add_option("--fps", o->fps, "With --presets: frames per second")->check(CLI::Range(0.001, 10000.0));
  s->add_option("--stride", o->stride, "Keep every K-th frame (the frame rate divided by K)")->check(CLI::PositiveNumber);
  s->add_option("--out", o->out, "Output pose-sequence JSON (written atomically)")->required();
  s->callback([o] {
    if (o->in.empty() == o->presets.empty()) throw_error("pose-sequence", "give exactly one of --in and --presets");
    const PoseSequence seq = o->in.empty() ? pose_sequence_preset(o->presets, o->frames, o->fps) : load_pose_sequence(o->in);
    const PoseSequence out = subsample(seq, o->stride);
    save_pose_sequence(o->out, out);
    std::printf("%s: %zu frames at %.6g fps (%.2f s)\n", o->out.c_str(), out.frames.size(), out.fps,
                out.frames.size() / out.fps);
  });
}

}  // namespace pd::app
