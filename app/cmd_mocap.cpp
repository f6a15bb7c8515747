// Subcommands: convert-mocap (BVH motion capture -> the body model's 24 joint rotations, subsampled,
// as an AMASS-style pose file; the pose prior of the body fit trains on it) and bench fit-stress
// (the body fit on damaged keypoints with the synthetic and the mocap pose prior).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>

#include "app/commands.h"
#include "core/body/body.h"
#include "core/eval/fit_stress.h"
#include "core/io/mocap.h"
#include "core/util/job.h"
#include "core/util/log.h"

#include <nlohmann/json.hpp>

namespace pd::app {

void add_mocap_commands(Commands& c) {
  struct Opts {
    std::vector<std::string> bvh;
    std::string out, body;
    MocapRetargetOptions retarget;
    bool list = false;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* s = c.root.add_subcommand(
      "convert-mocap", "Retarget BVH motion capture to the body model's joints (bone directions aligned), subsampled, as a pose file");
  s->add_option("--bvh", o->bvh, "BVH files or folders (searched recursively for *.bvh)")->required();
  s->add_option("--out", o->out, "Output pose file (.npz: poses (N,72), trans, mocap_framerate, clip)")->required();
  s->add_option("--body", o->body, "Body model whose rest joints the poses are for (default: the shipped body)");
  s->add_option("--stride", o->retarget.stride, "Keep every K-th frame")->check(CLI::PositiveNumber);
  s->add_option("--first-frame", o->retarget.first_frame, "Skip the frames before this one in every file")
      ->check(CLI::NonNegativeNumber);
  s->add_flag("--list", o->list, "Print each source file with its frame and pose counts");
  s->callback([o] {
    Body body(o->body.empty() ? default_body_path() : o->body);
    PosedBody rest = body.pose(BodyParams{});
    std::array<double, 72> joints{};
    for (int i = 0; i < 72; ++i) joints[i] = rest.joints[i];
    std::vector<std::string> sources;
    MocapPoses poses;
    run_with_progress_bar("convert-mocap",
                          [&](JobContext& ctx) { poses = convert_mocap(o->bvh, joints, o->retarget, &sources, &ctx); });
    save_mocap_poses(o->out, poses);
    if (o->list)
      for (const auto& line : sources) std::printf("%s\n", line.c_str());
    std::printf("%s: %zu poses from %zu files (every %d-th frame)\n", o->out.c_str(), poses.poses.size(), sources.size(),
                o->retarget.stride);
  });

  auto so = std::make_shared<FitStressOptions>();
  CLI::App* b = c.bench.add_subcommand(
      "fit-stress", "Body fit on the bundled sample with keypoints dropped and confidences perturbed, and on turned views of its true body, per pose prior (JSON)");
  b->add_option("--trials", so->trials, "Damaged keypoint sets")->check(CLI::PositiveNumber);
  b->add_option("--drop", so->drop, "Fraction of the detected keypoints dropped per trial")->check(CLI::Range(0.0, 0.95));
  b->add_option("--conf-noise", so->conf_noise, "Confidences multiplied by U(1 - x, 1)")->check(CLI::Range(0.0, 1.0));
  b->add_option("--px-noise", so->px_noise, "Gaussian keypoint position noise, px")->check(CLI::NonNegativeNumber);
  b->add_option("--seed", so->seed, "Random seed");
  b->add_option("--sample", so->sample_dir, "Sample folder (sample.png, sample_mask.png, sample_keypoints.json, sample_truth.json)");
  b->add_option("--mocap", so->mocap, "Mocap pose file for the mocap prior (default: the config's pose_prior_mocap)");
  b->add_option("--mix", so->mix, "Synthetic poses mixed into the mocap prior (default: the config's)");
  b->add_option("--views", so->view_yaws_deg,
                 "Turned views of the true body to fit from its visible keypoints, degrees (0 front, 90 its left, 180 back)");
  b->add_option("--view-trials", so->view_trials, "Damaged keypoint sets per turned view")->check(CLI::NonNegativeNumber);
  b->callback([so] { std::printf("%s\n", bench_fit_stress(*so).dump(1).c_str()); });
}

}  // namespace pd::app
