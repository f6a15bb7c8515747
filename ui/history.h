// One undo/redo history over the document the user edits: pose and shape, the outfit code,
// the cloth mask and the keypoints. Edits are not recorded where they happen: once per frame,
// when no edit is in progress (no widget held, no drag or stroke, no fit running), a document
// that differs from the last recorded one becomes one undo step - a slider drag, a brush stroke
// or a whole fit is one step. Ctrl+Z / Ctrl+Shift+Z (ui/menu_bar.cpp). Logic only, no ImGui.
#pragma once
#include <array>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "core/body/body.h"
#include "core/io/keypoints.h"
#include "core/io/mask.h"

namespace pd::ui {

struct AppState;

struct EditDoc {
  BodyParams params;
  std::vector<float> code;
  std::shared_ptr<const Mask> mask;  // shared between steps that did not change it
  bool has_keypoints = false;
  std::array<Keypoint, kBody25Count> keypoints{};
};

struct EditHistory {
  std::deque<EditDoc> undo, redo;  // newest last
  EditDoc recorded;                // the document as last recorded
  bool started = false;
  unsigned long steps = 0;         // edits recorded so far
  static constexpr size_t kMaxSteps = 100;
};

// The document of `s` now.
EditDoc current_doc(const AppState& s);
// Once per frame; `editing`: an edit is in progress (its end records it).
void track_edits(AppState& s, bool editing);
bool can_undo(const AppState& s);
bool can_redo(const AppState& s);
bool undo_edit(AppState& s);  // false when there is nothing to undo
bool redo_edit(AppState& s);
// Equal documents (what the history compares).
bool same_doc(const EditDoc& a, const EditDoc& b);

}  // namespace pd::ui
