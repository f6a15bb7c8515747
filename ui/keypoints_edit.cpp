// Keypoints step logic (no ImGui): the OpenPose keypoints on the photo - import, drag,
// confidence 0 / re-place, undo, atomic save; shown through s.overlays.
#include "ui/keypoints_edit.h"

#include <algorithm>

#include "core/util/error.h"
#include "ui/app_state.h"

namespace pd::ui {
namespace {

void push_keypoint_undo(KeypointsEdit& p) {
  if (p.people.empty()) return;
  p.keypoint_undo.push_back(p.people[p.person].points);
  while (p.keypoint_undo.size() > KeypointsEdit::kKeypointUndo) p.keypoint_undo.pop_front();
}

}  // namespace

const std::vector<std::array<int, 2>>& body25_edges() {
  static const std::vector<std::array<int, 2>> e = {
      {1, 0},   {0, 15},  {15, 17}, {0, 16},  {16, 18}, {1, 2},   {2, 3},   {3, 4},
      {1, 5},   {5, 6},   {6, 7},   {1, 8},   {8, 9},   {9, 10},  {10, 11}, {11, 24},
      {11, 22}, {22, 23}, {8, 12},  {12, 13}, {13, 14}, {14, 21}, {14, 19}, {19, 20}};
  return e;
}

PersonKeypoints* current_person(AppState& s) {
  KeypointsEdit& p = s.keypoints_edit;
  if (p.people.empty()) return nullptr;
  p.person = std::clamp(p.person, 0, static_cast<int>(p.people.size()) - 1);
  return &p.people[p.person];
}

bool import_keypoints(AppState& s, const std::string& path) {
  KeypointsEdit& p = s.keypoints_edit;
  try {
    std::vector<PersonKeypoints> people = read_openpose_people(path);  // pd::Error naming file + field
    if (people.empty()) throw_error(path, "field 'people' is empty: no person in the file");
    // The largest person, as the fit picks by default (read_openpose with index -1).
    const PersonKeypoints largest = read_openpose(path, -1);
    int pick = 0;
    for (size_t i = 0; i < people.size(); ++i)
      if (people[i].bbox() == largest.bbox() && people[i].num_detected() == largest.num_detected()) {
        pick = static_cast<int>(i);
        break;
      }
    p.people = std::move(people);
    p.person = pick;
    p.keypoints_source = path;
    p.keypoints_edited = false;
    p.keypoint_undo.clear();
    p.dragging = p.selected = -1;
    p.placing = false;
    p.keypoints_error.clear();
    s.steps[Step::Keypoints] = StepState::Done;
    show_keypoints(s);
    log_info("keypoints ", path, ": ", p.people.size(), " people, person ", pick, " (",
             p.people[pick].num_detected(), " detected)");
    return true;
  } catch (const std::exception& e) {
    p.keypoints_error = e.what();
    log_warning(p.keypoints_error);
    return false;
  }
}

bool select_person(AppState& s, int index) {
  KeypointsEdit& p = s.keypoints_edit;
  if (index < 0 || index >= static_cast<int>(p.people.size())) return false;
  p.person = index;
  p.keypoint_undo.clear();
  p.dragging = p.selected = -1;
  p.keypoints_edited = true;
  show_keypoints(s);
  return true;
}

bool save_keypoints_file(AppState& s, const std::string& path) {
  KeypointsEdit& p = s.keypoints_edit;
  try {
    if (p.people.empty()) throw_error(path, "no keypoints to save");
    write_openpose(path, p.people);  // atomic
    p.keypoints_error.clear();
    log_info("keypoints saved to ", path);
    return true;
  } catch (const std::exception& e) {
    p.keypoints_error = e.what();
    log_warning(p.keypoints_error);
    return false;
  }
}

int keypoint_at(const AppState& s, float x, float y, float radius_px) {
  const KeypointsEdit& p = s.keypoints_edit;
  if (p.people.empty()) return -1;
  const PersonKeypoints& pk = p.people[std::clamp(p.person, 0, static_cast<int>(p.people.size()) - 1)];
  int best = -1;
  float best_d = radius_px * radius_px;
  for (int k = 0; k < kBody25Count; ++k) {
    const Keypoint& kp = pk.points[k];
    if (kp.confidence <= 0) continue;
    const float d = (kp.x - x) * (kp.x - x) + (kp.y - y) * (kp.y - y);
    if (d <= best_d) best_d = d, best = k;
  }
  return best;
}

void set_keypoint(AppState& s, int index, float x, float y, float confidence) {
  PersonKeypoints* pk = current_person(s);
  if (!pk || index < 0 || index >= kBody25Count) return;
  push_keypoint_undo(s.keypoints_edit);
  pk->points[index] = {x, y, confidence};
  s.keypoints_edit.keypoints_edited = true;
  show_keypoints(s);
}

void keypoint_press(AppState& s, float x, float y, float radius_px) {
  KeypointsEdit& p = s.keypoints_edit;
  PersonKeypoints* pk = current_person(s);
  if (!pk) return;
  if (p.placing && p.selected >= 0) {
    p.placing = false;
    set_keypoint(s, p.selected, x, y, 1.0f);
    return;
  }
  const int k = keypoint_at(s, x, y, radius_px);
  p.selected = k;
  if (k >= 0) {
    push_keypoint_undo(p);  // the whole drag is one undo step
    p.dragging = k;
  }
  show_keypoints(s);
}

void keypoint_drag(AppState& s, float x, float y) {
  KeypointsEdit& p = s.keypoints_edit;
  PersonKeypoints* pk = current_person(s);
  if (!pk || p.dragging < 0) return;
  pk->points[p.dragging].x = std::clamp(x, 0.0f, float(std::max(0, s.photo.width - 1)));
  pk->points[p.dragging].y = std::clamp(y, 0.0f, float(std::max(0, s.photo.height - 1)));
  p.keypoints_edited = true;
  show_keypoints(s);
}

void keypoint_release(AppState& s) { s.keypoints_edit.dragging = -1; }

bool undo_keypoints(AppState& s) {
  KeypointsEdit& p = s.keypoints_edit;
  PersonKeypoints* pk = current_person(s);
  if (!pk || p.keypoint_undo.empty()) return false;
  pk->points = p.keypoint_undo.back();
  p.keypoint_undo.pop_back();
  p.dragging = -1;
  show_keypoints(s);
  return true;
}

}  // namespace pd::ui
