// make-capture: a synthetic capture folder (core/appearance/capture.h) of a dressed
// person, the way a PeopleSnapshot-style video shows one. A garment of the generator
// (core/garment/generate.h), draped by the cloth simulator (not the network), with a
// procedural texture (solid, stripes, checks or a printed pattern; seams darker than
// the cloth; seeded colours), on the default body with a skin tone and a head, shaded
// Lambert + ambient + a soft shadow term, over a plain backdrop:
//  * train: the body turns 360 degrees in place in an A-pose with some sway, seen by a
//    fixed camera;
//  * heldout_camera: frames of the same turn from a camera the training frames never
//    had (other elevation and distance);
//  * heldout_pose: poses from pose sequences never used in training;
//  * slow: one held-out motion at a quarter of its speed (consecutive frames).
// Per frame: RGB PNG, cloth mask, person mask, OpenPose BODY_25 JSON (projected
// joints + small noise); truth.json holds the body and camera. Deterministic per seed.
#pragma once
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace pd {

class JobContext;

struct MakeCaptureOptions {
  std::string out;
  int outfit = -1;               // index into the generator's outfit draw (>= 0), or
  bool random = false;           // a random outfit from the seed
  std::string outfit_class;      // optional: restrict to one class
  uint64_t seed = 0;
  int frames = 120;              // training frames (the turn)
  int heldout_camera = 12, heldout_pose = 12, slow = 24;
  int size = 512;                // square frames
  std::string body_path;         // "" = default body
  std::string garment_config;    // "" = assets/configs/garments.json
};

// Writes the folder (atomically per file; an existing capture.json is replaced last)
// and returns capture.json's content.
nlohmann::json make_capture(const MakeCaptureOptions& options, JobContext* ctx = nullptr);

}  // namespace pd
