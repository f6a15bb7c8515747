// One undo/redo history over pose, shape, outfit code, cloth mask and keypoints (ui/history.h).
#include "ui/history.h"

#include "ui/app_state.h"

namespace pd::ui {

namespace {

bool same_mask(const std::shared_ptr<const Mask>& a, const Mask& b) {
  if (!a) return b.empty();
  return a->width == b.width && a->height == b.height && a->data == b.data;
}

bool same_keypoints(const std::array<Keypoint, kBody25Count>& a, const std::array<Keypoint, kBody25Count>& b) {
  for (int i = 0; i < kBody25Count; ++i)
    if (a[i].x != b[i].x || a[i].y != b[i].y || a[i].confidence != b[i].confidence) return false;
  return true;
}

// The document now, sharing the recorded mask when it did not change (no copy per frame).
EditDoc doc_now(const AppState& s, const EditDoc* recorded) {
  EditDoc d;
  d.params = s.params;
  d.code = s.outfit.code;
  const Mask& m = s.mask_edit.mask;
  if (recorded && same_mask(recorded->mask, m))
    d.mask = recorded->mask;
  else if (!m.empty())
    d.mask = std::make_shared<const Mask>(m);
  const int person = s.keypoints_edit.person;
  if (person >= 0 && person < static_cast<int>(s.keypoints_edit.people.size())) {
    d.has_keypoints = true;
    d.keypoints = s.keypoints_edit.people[person].points;
  }
  return d;
}

void restore(AppState& s, const EditDoc& d) {
  const EditDoc now = doc_now(s, &d);
  if (s.params.pose != d.params.pose || s.params.betas != d.params.betas || s.params.trans != d.params.trans) {
    s.params = d.params;
    sync_euler_from_params(s);
    s.pose_dirty = true;
  }
  if (s.outfit.code != d.code && d.code.size() == s.outfit.code.size()) set_outfit_code(s, d.code);
  if (now.mask != d.mask) {
    s.mask_edit.mask = d.mask ? *d.mask : Mask{};
    s.mask_edit.mask_edited = true;
    show_mask(s);
  }
  if (d.has_keypoints && now.has_keypoints && !same_keypoints(now.keypoints, d.keypoints)) {
    s.keypoints_edit.people[s.keypoints_edit.person].points = d.keypoints;
    s.keypoints_edit.keypoints_edited = true;
    s.keypoints_edit.dragging = -1;
    show_keypoints(s);
  }
  s.history.recorded = doc_now(s, &d);
}

}  // namespace

bool same_doc(const EditDoc& a, const EditDoc& b) {
  if (a.params.pose != b.params.pose || a.params.betas != b.params.betas || a.params.trans != b.params.trans) return false;
  if (a.code != b.code || a.has_keypoints != b.has_keypoints) return false;
  if (a.has_keypoints && !same_keypoints(a.keypoints, b.keypoints)) return false;
  if (a.mask == b.mask) return true;
  if (!a.mask || !b.mask) return false;
  return a.mask->width == b.mask->width && a.mask->height == b.mask->height && a.mask->data == b.mask->data;
}

EditDoc current_doc(const AppState& s) { return doc_now(s, nullptr); }

void track_edits(AppState& s, bool editing) {
  EditHistory& h = s.history;
  if (!h.started) {
    h.recorded = doc_now(s, nullptr);
    h.started = true;
    return;
  }
  if (editing) return;
  EditDoc now = doc_now(s, &h.recorded);
  // A code of another length is a (re)loaded model's first code, not an edit.
  if (now.code.size() != h.recorded.code.size()) h.recorded.code = now.code;
  if (same_doc(now, h.recorded)) return;
  h.undo.push_back(std::move(h.recorded));
  while (h.undo.size() > EditHistory::kMaxSteps) h.undo.pop_front();
  h.redo.clear();
  h.recorded = std::move(now);
  ++h.steps;
}

bool can_undo(const AppState& s) { return !s.history.undo.empty(); }
bool can_redo(const AppState& s) { return !s.history.redo.empty(); }

bool undo_edit(AppState& s) {
  EditHistory& h = s.history;
  if (h.undo.empty()) return false;
  EditDoc target = std::move(h.undo.back());
  h.undo.pop_back();
  h.redo.push_back(std::move(h.recorded));
  restore(s, target);
  return true;
}

bool redo_edit(AppState& s) {
  EditHistory& h = s.history;
  if (h.redo.empty()) return false;
  EditDoc target = std::move(h.redo.back());
  h.redo.pop_back();
  h.undo.push_back(std::move(h.recorded));
  restore(s, target);
  return true;
}

}  // namespace pd::ui
