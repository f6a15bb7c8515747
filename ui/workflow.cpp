#include "ui/workflow.h"

#include "core/util/error.h"

namespace pd::ui {

const char* step_name(Step step) {
  switch (step) {
    case Step::Input: return "Input";
    case Step::Mask: return "Mask";
    case Step::Keypoints: return "Keypoints";
    case Step::Body: return "Body";
    case Step::Outfit: return "Outfit";
    case Step::Appearance: return "Appearance";
    case Step::PoseShape: return "Pose & Shape";
    case Step::Render: return "Render";
    case Step::Export: return "Export";
    case Step::Dataset: return "Dataset";
  }
  return "";
}

Step step_from_name(const std::string& name) {
  for (int i = 0; i < kStepCount; ++i)
    if (name == step_name(static_cast<Step>(i))) return static_cast<Step>(i);
  throw_error("workflow step", "no step named '" + name + "'");
}

Step step_at(int index) {
  if (index < 0 || index >= kStepCount)
    throw_error("workflow step", "index " + std::to_string(index) + " out of range 0.." + std::to_string(kStepCount - 1));
  return static_cast<Step>(index);
}

const char* step_state_name(StepState st) {
  switch (st) {
    case StepState::NotStarted: return "not started";
    case StepState::Running: return "running";
    case StepState::Done: return "done";
    case StepState::Stale: return "stale";
  }
  return "";
}

}  // namespace pd::ui
