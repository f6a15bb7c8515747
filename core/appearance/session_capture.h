// A capture folder made from a fit session (capture-appearance --session; the GUI's Appearance
// step): the appearance of a photo or a video the user fitted, in the layout of
// core/appearance/capture.h. One frame per fitted frame (the photo; or the fitted frames of the
// session's video.json, at most `max_frames` of them evenly spread), each cut to its body-fit
// crop: <name>.png, <name>_cloth.png, <name>_person.png, <name>_keypoints.json (crop pixels), and
// fitted.json, truth.json's format holding the fits (the video's one shape, each frame's pose,
// translation and crop camera). capture.json names the session and holds its outfit code, which
// the trainer then keeps (capture_train.h, body mode "fitted"). The person mask is the file of
// `person_masks` with the frame's number (the photo's session person mask for a photo), else
// GrabCut seeded by the cloth mask and the fitted body's silhouette (session_person_mask).
#pragma once
#include <string>
#include <vector>

#include "core/body/body.h"
#include "core/geom/camera.h"
#include "core/io/image.h"
#include "core/io/keypoints.h"
#include "core/io/mask.h"

namespace pd {

class JobContext;

struct SessionCaptureOptions {
  std::string session;       // fit session folder (a photo's or a video's)
  std::string out;           // capture folder to write (created; its capture.json written last)
  std::string person_masks;  // optional folder of person masks matched by frame number
  int max_frames = 0;        // > 0: at most this many frames (evenly spread over the fitted ones)
};

struct SessionCaptureResult {
  int frames = 0;                     // written
  int derived_person_masks = 0;       // of which the person mask came from GrabCut
  std::vector<std::string> skipped;   // "<frame>: why" (e.g. a propagated mask the session did not keep)
};

// pd::Error naming the session file for a session without an outfit code, or when no frame can
// be written; frames that cannot be used are skipped with a message.
SessionCaptureResult write_session_capture(const SessionCaptureOptions& options, JobContext* ctx = nullptr);

// One frame of a capture made from fits: the whole image, its cloth mask, the person mask (empty:
// derived by session_person_mask), keypoints (image pixels), the body-fit crop, the fitted body
// and its camera in the crop.
struct FittedFrame {
  std::string name, split = "train";  // the frame's name in the capture ("train/0003") and split
  int number = 0;                     // the video's frame number (0 for a photo)
  ImageU8 image;
  Mask cloth, person;
  PersonKeypoints keypoints;
  CropTransform crop;
  Camera camera;
  BodyParams body;
};
// Adds `frames` (cut to their crops) to the capture folder `out` made by write_session_capture
// (held-out frames fitted separately, e.g. by eval-video): their files, their fitted.json
// entries and their capture.json rows (rewritten last, atomically). pd::Error when `out` is not
// such a capture, a name is taken, or a crop's size differs from the capture's.
void append_fitted_frames(const std::string& out, const std::vector<FittedFrame>& frames, const Body& body,
                          SessionCaptureResult* result = nullptr);

// The person's silhouette in `image`: GrabCut with the cloth mask as certain foreground, the
// body silhouette (grown by a few pixels) as probable foreground, the rest of a box around them
// as probable background and everything outside as background; the cloth mask always inside.
// Falls back to cloth | body when GrabCut keeps less than half of the body silhouette.
Mask session_person_mask(const ImageU8& image, const Mask& cloth, const Mask& body_silhouette);

// The silhouette of a posed body through `camera` (camera.width x camera.height).
Mask body_silhouette(const Body& body, const BodyParams& params, const Camera& camera);

}  // namespace pd
