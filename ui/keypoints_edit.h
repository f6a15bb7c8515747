// The Keypoints step (ui/keypoints_edit.cpp): the OpenPose BODY_25 keypoints being edited on the
// photo - import (all people, the largest picked), drag, confidence 0 / re-place, undo, atomic
// save. Coordinates are image pixels. Functions that can fail return false and leave the
// keypoints in place; the error goes to s.keypoints_edit.keypoints_error and the log.
#pragma once
#include <array>
#include <deque>
#include <string>
#include <vector>

#include "core/io/keypoints.h"

namespace pd::ui {

struct AppState;

struct KeypointsEdit {
  std::vector<PersonKeypoints> people;  // all people of the imported file (edits go to `person`)
  int person = 0;
  std::string keypoints_source;
  bool keypoints_edited = false;
  std::string keypoints_error;
  std::deque<std::array<Keypoint, kBody25Count>> keypoint_undo;
  int dragging = -1;               // keypoint being dragged (-1: none)
  int selected = -1;               // last picked keypoint (panel: confidence 0 / re-place)
  bool placing = false;            // the next click places `selected`
  std::string save_keypoints_path; // panel field
  static constexpr size_t kKeypointUndo = 32;
};

bool import_keypoints(AppState& s, const std::string& path);  // picks the largest person
bool select_person(AppState& s, int index);
bool save_keypoints_file(AppState& s, const std::string& path);  // OpenPose JSON, all people, atomic
PersonKeypoints* current_person(AppState& s);  // nullptr when none imported
// Nearest keypoint (confidence > 0) within radius_px of (x, y), else -1.
int keypoint_at(const AppState& s, float x, float y, float radius_px);
// Mouse on the image in the Keypoints step: press picks (or places the selected missing one),
// drag moves, release ends the drag (one undo step).
void keypoint_press(AppState& s, float x, float y, float radius_px);
void keypoint_drag(AppState& s, float x, float y);
void keypoint_release(AppState& s);
void set_keypoint(AppState& s, int index, float x, float y, float confidence);  // undoable
bool undo_keypoints(AppState& s);
// BODY_25 skeleton edges (pairs of keypoint indices).
const std::vector<std::array<int, 2>>& body25_edges();

}  // namespace pd::ui
