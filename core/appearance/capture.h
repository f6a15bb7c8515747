// Capture folders: the frames an appearance is captured from (docs/FORMATS.md
// "Capture folder"). make-capture writes them for synthetic people; a user's own
// video frames follow the same layout.
//
//   DIR/capture.json   {"version":1, "kind":"pointdrape-capture", "width":W, "height":H,
//                       "body_model":"default"|file, "outfit_class":..., "seed":S,
//                       "frames":[{"name":"train/0000", "split":"train"}, ...]}
//   DIR/<name>.png            RGB frame (W x H)
//   DIR/<name>_cloth.png      cloth mask (0/255)
//   DIR/<name>_person.png     person mask (0/255, the cloth included)
//   DIR/<name>_keypoints.json OpenPose BODY_25 (optional for training with --body truth)
//   DIR/truth.json    (optional) {"version":1, "betas":[10],
//                       "frames":{"<name>":{"pose":[72], "trans":[3], "camera":{...}}}}
//   DIR/fitted.json   (a capture made from a fit session) the fits, truth.json's format;
//                     capture.json then holds "code": the session's outfit code
// Splits: "train" (the turn-in-place frames), "heldout_camera" (a camera the training
// frames never had), "heldout_pose" (poses never used in training), "slow" (a held-out
// motion at a quarter of its speed, consecutive frames: the flicker measure).
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/body/body.h"
#include "core/geom/camera.h"
#include "core/io/image.h"
#include "core/io/keypoints.h"
#include "core/io/mask.h"

namespace pd {

struct CaptureFrame {
  std::string name, split;
  ImageU8 rgb;  // 3 channels
  Mask cloth, person;
  bool has_keypoints = false;
  PersonKeypoints keypoints;
  bool has_truth = false;
  BodyParams body;  // truth (when has_truth)
  Camera camera;    // truth (when has_truth), for this frame's (possibly resized) pixels
};

struct CaptureLoadOptions {
  std::vector<std::string> splits;  // empty: all
  int width = 0;                    // > 0: frames resized to this width (height keeps the aspect)
  bool truth = true;                // read truth.json when present
  // The file of the frames' bodies and cameras read as the truth: "fitted.json" for a capture
  // made from a fit session (session_capture.h; the same format).
  std::string bodies_file = "truth.json";
  int max_frames = 0;               // > 0: at most this many frames per split (evenly spaced)
};

struct Capture {
  std::string dir;
  int width = 0, height = 0;  // of the loaded (possibly resized) frames
  nlohmann::json info;        // capture.json
  std::vector<float> betas;   // truth betas (empty without truth)
  std::vector<CaptureFrame> frames;
  std::vector<const CaptureFrame*> split(const std::string& name) const;
};

// Errors (pd::Error naming the file): no capture.json / wrong version or kind, a frame
// or mask missing, frames of different sizes, a person mask that covers nothing, a
// frame listed in truth.json missing or malformed.
Capture load_capture(const std::string& dir, const CaptureLoadOptions& options = {});

}  // namespace pd
