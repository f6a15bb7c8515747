// A fit's session folder (the files: core/io/session_io.h): session.json holds the inputs
// (absolute paths, and "sources": where each came from, a file or kEditedInApp), the crop,
// cameras, body parameters, outfit code and metrics; outfit.ply the outfit points in the
// image's pose (world frame); overlay.png the crop with the fitted body and visible points;
// keypoints.json the person used (crop pixels); the inputs edited in the app are saved beside
// them (edited_mask.png, edited_keypoints.json) and named by session.json's inputs, so the
// session reopens with them. A session without "sources" (older) read as all files.
#pragma once
#include <string>

#include "core/fit/fit_pipeline.h"

namespace pd {

// Writes the whole folder atomically (a staging folder swapped in: core/io/session_io.h); a save
// that fails leaves the old session as it was.
void save_session(const std::string& dir, const FitSession& session);
// pd::Error naming file and field: of another version, files that do not match session.json's
// manifest, a crop scale <= 0, non-finite or absurd body parameters (body_params_check.h).
FitSession load_session(const std::string& dir);

}  // namespace pd
