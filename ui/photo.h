// The Input step's photo (ui/photo.cpp): an image file, an image folder entry or a video frame,
// shown at once as the image-view backdrop (AppState::overlays) through a working camera. The
// mask and keypoints edited on it are ui/mask_edit.h and ui/keypoints_edit.h.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "ui/workflow.h"

namespace pd::ui {

struct AppState;

struct PhotoInputs {
  bool attempted = false;          // the Input/Mask/Keypoints steps load the inputs once, lazily
  std::string source;              // what was chosen: an image, an image folder or a video
  std::string image_file;          // the image file shown (the folder's entry; the video itself)
  std::vector<std::string> folder; // image folder: its images (sorted)
  int frame = 0, frame_count = 1;  // folder index or video frame, and how many there are
  bool is_video = false;
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;        // width*height*3
  std::string error;               // last photo error (shown in the Input panel)
  unsigned long shown_session = 0; // s.overlays.version the overlays were last pushed into
};

// Every function that can fail returns false and leaves the previous photo in place; the error
// (naming the file and the expectation) goes to s.photo.error and the log. A new photo closes
// an open session and keeps the mask only when the size is the same.
bool load_photo(AppState& s, const std::string& path, int frame = 0);  // image, image folder or video
bool set_photo_frame(AppState& s, int frame);                          // folder entry / video frame
// The fit's inputs from s.fit (empty = the bundled sample): photo, mask, keypoints.
void load_photo_inputs(AppState& s);
void update_photo(AppState& s);  // once per frame: lazy load, overlays on a new session, GrabCut results
bool is_photo_step(Step step);   // Input, Mask or Keypoints

// The current mask / the current person's keypoints into s.overlays (tinted mask; keypoints
// and skeleton on the overlay camera's rays).
void show_mask(AppState& s);
void show_keypoints(AppState& s);

}  // namespace pd::ui
