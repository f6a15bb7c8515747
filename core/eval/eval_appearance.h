// eval-appearance: the appearance benchmark. For each capture folder (held out from the
// renderer prior): capture it with our method (outfit points + body descriptors) and with
// the baseline (the same renderer and trainer, descriptors on the body mesh's vertices only:
// a StylePeople-like body texture), then score the held-out frames (heldout_camera +
// heldout_pose) on the person crop (core/appearance/capture_train.h score_frames) and the
// flicker on the slow split. One JSON object: overall, per capture and per garment class,
// for ours and the baseline.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/appearance/capture_train.h"

namespace pd {

class JobContext;

struct EvalAppearanceOptions {
  std::vector<std::string> captures;
  CaptureTrainOptions train;  // body mode, init, config, iterations, minutes, seed (captures/out ignored)
  std::string work_dir;       // where the appearance files go ("" = a temporary folder, removed)
  bool baseline = true;
};

nlohmann::json eval_appearance(const EvalAppearanceOptions& options, JobContext* ctx = nullptr);

}  // namespace pd
