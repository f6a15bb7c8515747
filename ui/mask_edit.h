// The Mask step (ui/mask_edit.cpp): the cloth mask being edited on the photo - import in every
// core/io/mask.h format, GrabCut as a job from a box, brush strokes, undo, atomic save.
// Coordinates are image pixels. Functions that can fail return false and leave the mask in
// place; the error goes to s.mask_edit.mask_error and the log.
#pragma once
#include <array>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "core/io/mask.h"
#include "core/util/job.h"

namespace pd::ui {

struct AppState;

// The binary mask the UI edits (rows top to bottom, 0/1).
using MaskImage = Mask;

enum class MaskTool : int { Box = 0, Foreground = 1, Background = 2 };

struct MaskEdit {
  MaskImage mask;                  // the current cloth mask (empty: none)
  std::string mask_source;         // file it came from ("" = drawn / none)
  bool mask_edited = false;        // changed since it was imported (GrabCut, strokes)
  int mask_format = 0;             // pd::MaskFormat as int: 0 auto, 1 binary, 2 labels, 3 rgba
  std::vector<int> mask_classes = kClothingLabelIds;  // label-map ids that are cloth
  std::string mask_error;          // last mask error (shown in the Mask panel)
  std::deque<MaskImage> mask_undo; // previous masks, newest last (at most kMaskUndo)
  MaskTool tool = MaskTool::Box;
  int brush_px = 8;
  std::array<int, 4> box{0, 0, 0, 0};  // the box being dragged / last GrabCut box (image px)
  bool box_dragging = false, stroking = false;
  std::array<int, 2> stroke_last{0, 0};
  std::vector<std::array<int, 3>> strokes;  // x, y, foreground? of painted stroke points (GrabCut re-run)
  Snapshot<MaskImage> grabcut_result;  // before grabcut_job: outlives its thread
  unsigned long grabcut_seen = 0;
  bool grabcut_reported = true;
  Job grabcut_job;
  std::string save_mask_path;      // panel field
  static constexpr size_t kMaskUndo = 8;
};

bool import_mask(AppState& s, const std::string& path);  // with mask_edit.mask_format / mask_classes
bool save_mask_file(AppState& s, const std::string& path);  // 0/255 PNG, atomic
void set_mask(AppState& s, MaskImage m);  // the previous mask goes onto the undo stack
bool undo_mask(AppState& s);
// GrabCut as a job: from `box` (x0, y0, x1, y1), or box all zero: re-run on the current mask
// with the painted strokes.
bool start_grabcut(AppState& s, std::array<int, 4> box);
bool grabcut_running(const AppState& s);
void update_grabcut(AppState& s);  // once per frame (update_photo): takes a finished GrabCut
void mask_stroke_begin(AppState& s, int x, int y, bool foreground);  // paints (brush_px), undoable
void mask_stroke_to(AppState& s, int x, int y);
void mask_stroke_end(AppState& s);
// Mouse on the image in the Mask step (the current tool): press, drag, release.
void mask_tool_press(AppState& s, float x, float y);
void mask_tool_drag(AppState& s, float x, float y);
void mask_tool_release(AppState& s, float x, float y);

}  // namespace pd::ui
