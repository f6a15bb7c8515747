// The Export step (ui/export.cpp): the opened fit session's outfit written as PLY, OBJ or glb
// (core/export/export.h) as a pd::Job; the panel (ui/panel_export.cpp) sets the options and
// shows the progress; a failure becomes the error modal.
#pragma once
#include <string>

#include "core/util/job.h"

namespace pd::ui {

struct AppState;

struct ExportRun {
  int format = 2;              // 0 ply, 1 obj, 2 glb (core/export ExportFormat order)
  std::string pose;            // "" = the fitted pose, else a preset name or a pose .json
  int frames = 1;              // glb: frames of the animation from the rest pose to the pose
  float fps = 30.0f;
  bool use_sequence = false;   // glb: animate the pose sequence loaded in Pose & Shape instead
  std::string appearance;      // "" = class colour
  std::string out = "outfit.glb";
  std::string last_summary;    // the last export: file, frames, points, colours, mesh size, time; or ""
  std::string last_error;
  bool reported = true;        // the last job's end was handled
  std::string pending_summary;  // written by the job, read once it ended
  Job job;
};

// The file name `out` should have for `format` (its extension replaced).
std::string export_path_for_format(const std::string& out, int format);
// Starts the export of the opened session. pd::Error when no session is open, an export runs,
// or the output path is empty.
void start_export(AppState& s);
// Once per frame: at the end of a job the summary is kept or the error modal shown.
void update_export(AppState& s);
bool export_running(const AppState& s);

}  // namespace pd::ui
