#include "core/io/keypoints.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/json.h"

namespace pd {

const char* const kBody25Names[kBody25Count] = {
    "nose",       "neck",           "right_shoulder", "right_elbow", "right_wrist",     "left_shoulder",
    "left_elbow", "left_wrist",     "mid_hip",        "right_hip",   "right_knee",      "right_ankle",
    "left_hip",   "left_knee",      "left_ankle",     "right_eye",   "left_eye",        "right_ear",
    "left_ear",   "left_big_toe",   "left_small_toe", "left_heel",   "right_big_toe",   "right_small_toe",
    "right_heel"};

const int kCoco18ToBody25[kCoco18Count] = {0, 1, 2, 3, 4, 5, 6, 7, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18};

int PersonKeypoints::num_detected(float min_conf) const {
  int n = 0;
  for (const auto& p : points) n += p.confidence > min_conf;
  return n;
}

std::array<float, 4> PersonKeypoints::bbox(float min_conf) const {
  float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
  for (const auto& p : points)
    if (p.confidence > min_conf) {
      x0 = std::min(x0, p.x);
      y0 = std::min(y0, p.y);
      x1 = std::max(x1, p.x);
      y1 = std::max(y1, p.y);
    }
  if (x1 < x0) return {0, 0, 0, 0};
  return {x0, y0, x1, y1};
}

std::vector<PersonKeypoints> parse_openpose_json(const std::string& text, const std::string& where) {
  nlohmann::json j = parse_json(text, where);
  if (!j.is_object() || !j.contains("people") || !j["people"].is_array())
    throw_error(where, "expected an OpenPose JSON object with a \"people\" array");
  // OpenPose reports the people of one image: thousands mean a corrupt or wrong file.
  constexpr size_t kMaxPeople = 1000;
  if (j["people"].size() > kMaxPeople)
    throw_error(where + ": people", "has " + std::to_string(j["people"].size()) + " entries, more than the limit of " +
                                        std::to_string(kMaxPeople) + " people in one image");
  std::vector<PersonKeypoints> people;
  for (size_t i = 0; i < j["people"].size(); ++i) {
    const auto& p = j["people"][i];
    std::string field = "people[" + std::to_string(i) + "].pose_keypoints_2d";
    if (!p.is_object() || !p.contains("pose_keypoints_2d") || !p["pose_keypoints_2d"].is_array())
      throw_error(where + ": " + field, "missing (expected an array of x, y, confidence triples)");
    const auto& a = p["pose_keypoints_2d"];
    PersonKeypoints k;
    int n = 0;
    if (a.size() == 3 * kBody25Count) {
      k.layout = KeypointLayout::Body25;
      n = kBody25Count;
    } else if (a.size() == 3 * kCoco18Count) {
      k.layout = KeypointLayout::Coco18;
      n = kCoco18Count;
    } else {
      throw_error(where + ": " + field, "has " + std::to_string(a.size()) +
                                            " numbers, expected 75 (BODY_25) or 54 (COCO-18)");
    }
    for (int q = 0; q < n; ++q) {
      float v[3];
      for (int c = 0; c < 3; ++c) {
        const auto& e = a[3 * q + c];
        if (!e.is_number()) throw_error(where + ": " + field, "value " + std::to_string(3 * q + c) + " is not a number");
        v[c] = e.get<float>();
        if (!std::isfinite(v[c])) throw_error(where + ": " + field, "value " + std::to_string(3 * q + c) + " is not finite");
      }
      int dst = k.layout == KeypointLayout::Body25 ? q : kCoco18ToBody25[q];
      k.points[dst] = {v[0], v[1], std::clamp(v[2], 0.0f, 1.0f)};
    }
    people.push_back(k);
  }
  return people;
}

std::vector<PersonKeypoints> read_openpose_people(const std::string& path) {
  return parse_openpose_json(read_file(path), path);
}

PersonKeypoints read_openpose(const std::string& path, int index) {
  auto people = read_openpose_people(path);
  if (people.empty()) throw_error(path, "no person in \"people\"");
  if (index >= 0) {
    if (index >= int(people.size()))
      throw_error(path, "person index " + std::to_string(index) + " out of range (file has " +
                            std::to_string(people.size()) + " people)");
    return people[index];
  }
  int best = 0;
  double best_area = -1;
  int best_n = -1;
  for (size_t i = 0; i < people.size(); ++i) {
    auto b = people[i].bbox(0.05f);
    double area = double(b[2] - b[0]) * double(b[3] - b[1]);
    int n = people[i].num_detected(0.05f);
    if (area > best_area || (area == best_area && n > best_n)) {
      best = int(i);
      best_area = area;
      best_n = n;
    }
  }
  return people[best];
}

std::string openpose_json(const std::vector<PersonKeypoints>& people) {
  nlohmann::json j;
  j["version"] = 1.3;
  j["people"] = nlohmann::json::array();
  for (const auto& k : people) {
    nlohmann::json a = nlohmann::json::array();
    if (k.layout == KeypointLayout::Body25) {
      for (const auto& p : k.points) a.insert(a.end(), {p.x, p.y, p.confidence});
    } else {
      for (int q = 0; q < kCoco18Count; ++q) {
        const auto& p = k.points[kCoco18ToBody25[q]];
        a.insert(a.end(), {p.x, p.y, p.confidence});
      }
    }
    nlohmann::json person;
    person["person_id"] = {-1};
    person["pose_keypoints_2d"] = a;
    j["people"].push_back(person);
  }
  return j.dump(1) + "\n";
}

void write_openpose(const std::string& path, const std::vector<PersonKeypoints>& people) {
  write_file_atomic(path, openpose_json(people));
}

}  // namespace pd
