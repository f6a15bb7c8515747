// 2D body keypoints in OpenPose JSON (BODY_25 and COCO-18).
// File: {"version":..., "people":[{"pose_keypoints_2d":[x0,y0,c0, x1,y1,c1, ...], ...}]}.
// Pixels of the image the keypoints were detected on (x right, y down); c = confidence
// in [0,1], 0 = not detected.
#pragma once
#include <array>
#include <string>
#include <vector>

namespace pd {

enum class KeypointLayout { Body25, Coco18 };

constexpr int kBody25Count = 25;
constexpr int kCoco18Count = 18;
// BODY_25 names in order (0 nose, 1 neck, 2-4 right shoulder/elbow/wrist, ...).
extern const char* const kBody25Names[kBody25Count];
// COCO-18 index -> BODY_25 index (COCO-18 = BODY_25 without mid-hip and feet).
extern const int kCoco18ToBody25[kCoco18Count];

struct Keypoint {
  float x = 0, y = 0, confidence = 0;
};

// One person, always stored in BODY_25 order (COCO-18 input fills the
// missing mid-hip and feet with confidence 0); `layout` remembers the source
// so writing round-trips.
struct PersonKeypoints {
  KeypointLayout layout = KeypointLayout::Body25;
  std::array<Keypoint, kBody25Count> points{};
  int num_detected(float min_conf = 0.0f) const;
  // Bounding box {x0, y0, x1, y1} of keypoints with confidence > min_conf (zeros when none).
  std::array<float, 4> bbox(float min_conf = 0.0f) const;
};

// Reads every person of an OpenPose JSON file. Errors (pd::Error naming the file and
// the field): missing/unparsable file, no "people" array, pose_keypoints_2d length that
// is neither 75 (BODY_25) nor 54 (COCO-18), non-numeric or non-finite values, more than
// 1000 people.
std::vector<PersonKeypoints> read_openpose_people(const std::string& path);
// One person: `index` >= 0 picks that person; -1 picks the largest (keypoint box area,
// ties by detected count). Errors when the file has nobody or the index is out of range.
PersonKeypoints read_openpose(const std::string& path, int index = -1);
// Writes OpenPose JSON (version 1.3) with each person in its own layout, atomically.
void write_openpose(const std::string& path, const std::vector<PersonKeypoints>& people);
// Parses/serialises the JSON text itself (`where` names the source in errors).
std::vector<PersonKeypoints> parse_openpose_json(const std::string& text, const std::string& where);
std::string openpose_json(const std::vector<PersonKeypoints>& people);

}  // namespace pd
