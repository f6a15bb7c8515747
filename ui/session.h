// The opened fit session (ui/session.cpp): `pointdrape --session DIR` or the end of a GUI fit.
// Its photo, mask and keypoints are shown through AppState::overlays; what stays here is the
// session itself: its folder and the fit's results.
#pragma once
#include <string>
#include <vector>

#include "core/body/body.h"

namespace pd::ui {

struct AppState;

struct SessionView {
  std::string dir;                    // the open session folder ("" = none)
  std::string error;                  // the last open error (also in the modal)
  std::vector<float> fitted_points;   // the fitted outfit cloud from outfit.ply
  std::vector<float> code;            // the fitted outfit code
  BodyParams body;                    // the fitted body
  std::string body_path, model_source;
  double mask_iou = 0, reproj_px = 0;
};

// Throws pd::Error for a bad folder (the state is left as it was); the outfit is then re-draped
// live from the session's code, the photo shown through the session camera.
void open_session(AppState& s, const std::string& dir);

}  // namespace pd::ui
