// The workflow steps (left panel, DESIGN.md's order) as an enum, their names (shown in the
// step list and persisted in ui_state.json) and the state each step is in.
#pragma once
#include <string>

namespace pd::ui {

// In the order of the step list; the value is the step's position in it.
enum class Step : int { Input, Mask, Keypoints, Body, Outfit, Appearance, PoseShape, Render, Export, Dataset };
constexpr int kStepCount = static_cast<int>(Step::Dataset) + 1;

// "Input", "Mask", ..., "Pose & Shape", ...: the name shown and persisted.
const char* step_name(Step step);
// The step named `name` (step_name's inverse); pd::Error("workflow step: ...") for an unknown name.
Step step_from_name(const std::string& name);
// The step at position `index` of the list; pd::Error for an index outside 0..kStepCount-1.
Step step_at(int index);

// State of a workflow step (left panel), as DESIGN.md describes.
enum class StepState { NotStarted, Running, Done, Stale };
const char* step_state_name(StepState st);

}  // namespace pd::ui
