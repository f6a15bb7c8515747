#include "core/garment/pose_sequences.h"

#include <cmath>

#include "core/util/error.h"

namespace pd {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
enum J { Pelvis = 0, LHip = 1, RHip = 2, Spine1 = 3, LKnee = 4, RKnee = 5, Spine2 = 6, LAnkle = 7, RAnkle = 8,
         Spine3 = 9, Neck = 12, LCollar = 13, RCollar = 14, Head = 15, LShoulder = 16, RShoulder = 17, LElbow = 18,
         RElbow = 19, LWrist = 20, RWrist = 21 };

void set(std::array<float, 72>& p, int j, double x, double y, double z) {
  p[3 * j] = static_cast<float>(x * kDeg);
  p[3 * j + 1] = static_cast<float>(y * kDeg);
  p[3 * j + 2] = static_cast<float>(z * kDeg);
}

// Arms hanging at `down` degrees below horizontal (0 = T-pose), swung forward by `fwd`.
void arms(std::array<float, 72>& p, double down_l, double down_r, double fwd_l = 0, double fwd_r = 0) {
  set(p, LShoulder, 0, -fwd_l, -down_l);
  set(p, RShoulder, 0, fwd_r, down_r);
}

struct Limit { int joint; double lo[3], hi[3]; };
// Joint limits for random poses (degrees, per axis-angle component).
const Limit kLimits[] = {
    {Spine1, {-12, -15, -10}, {25, 15, 10}},  {Spine2, {-8, -12, -8}, {15, 12, 8}},
    {Spine3, {-8, -12, -8}, {15, 12, 8}},     {Neck, {-20, -30, -15}, {30, 30, 15}},
    {Head, {-15, -20, -10}, {20, 20, 10}},    {LHip, {-75, -20, -5}, {25, 20, 35}},
    {RHip, {-75, -20, -35}, {25, 20, 5}},     {LKnee, {0, 0, 0}, {100, 0, 0}},
    {RKnee, {0, 0, 0}, {100, 0, 0}},          {LAnkle, {-20, -10, -10}, {20, 10, 10}},
    {RAnkle, {-20, -10, -10}, {20, 10, 10}},  {LCollar, {-5, -10, -10}, {5, 10, 15}},
    {RCollar, {-5, -10, -15}, {5, 10, 10}},   {LShoulder, {-30, -45, -80}, {30, 45, 55}},
    {RShoulder, {-30, -45, -55}, {30, 45, 80}}, {LElbow, {0, -110, 0}, {0, 0, 0}},
    {RElbow, {0, 0, 0}, {0, 110, 0}},         {LWrist, {-20, -20, -30}, {20, 20, 30}},
    {RWrist, {-20, -20, -30}, {20, 20, 30}},
};

bool is_standing(const std::array<float, 72>& p) {
  auto deg = [&](int j, int k) { return p[3 * j + k] / kDeg; };
  return std::abs(deg(LHip, 0)) < 25 && std::abs(deg(RHip, 0)) < 25 && deg(LKnee, 0) < 30 && deg(RKnee, 0) < 30 &&
         std::abs(deg(LHip, 2)) < 20 && std::abs(deg(RHip, 2)) < 20 && std::abs(deg(Pelvis, 0)) < 15;
}

}  // namespace

const std::vector<std::string>& pose_sequence_names() {
  static const std::vector<std::string> k = {"walk", "arm-raise", "squat", "turn", "leg-lift", "a-t", "random"};
  return k;
}

SequencePose random_pose(std::mt19937_64& rng, double amount) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  SequencePose s;
  for (const Limit& l : kLimits)
    for (int k = 0; k < 3; ++k) {
      double lo = l.lo[k] * amount, hi = l.hi[k] * amount;
      s.pose[3 * l.joint + k] = static_cast<float>((lo + (hi - lo) * U(rng)) * kDeg);
    }
  // Keep most random poses upright: arms mostly below horizontal, mild global yaw.
  s.pose[3 * Pelvis + 1] = static_cast<float>((U(rng) * 2 - 1) * 60 * kDeg);
  s.standing = is_standing(s.pose);
  return s;
}

std::vector<SequencePose> make_pose_sequence(const std::string& name, int count, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  auto jit = [&](double a, double rel) { return a * (1 + rel * (2 * U(rng) - 1)); };
  std::vector<SequencePose> out;
  const double phase0 = U(rng);
  const double arm_down = jit(65, 0.15);
  for (int i = 0; i < count; ++i) {
    const double t = count > 1 ? static_cast<double>(i) / (count - 1) : 0.0;  // 0..1 along the sequence
    std::array<float, 72> p{};
    if (name == "walk") {
      const double ph = 2 * 3.14159265358979 * (phase0 + static_cast<double>(i) / count);
      const double amp = jit(25, 0.3);
      set(p, LHip, -amp * std::sin(ph), 0, 3);
      set(p, RHip, amp * std::sin(ph), 0, -3);
      set(p, LKnee, 8 + 35 * std::max(0.0, std::sin(ph + 1.2)), 0, 0);
      set(p, RKnee, 8 + 35 * std::max(0.0, -std::sin(ph + 1.2)), 0, 0);
      set(p, Spine1, 0, 4 * std::sin(ph), 0);
      arms(p, arm_down, arm_down, 20 * std::sin(ph), -20 * std::sin(ph));
      set(p, LElbow, 0, -15, 0);
      set(p, RElbow, 0, 15, 0);
    } else if (name == "arm-raise") {
      const double up = -arm_down + t * jit(140, 0.15);  // from hanging to above the horizontal
      const double side = U(rng) < 0.5 ? 1 : 0.5;
      arms(p, -up, -up * side, jit(10, 1), jit(10, 1));
    } else if (name == "squat") {
      const double s = std::sin(3.14159265358979 * t) * jit(1.0, 0.2);
      set(p, Pelvis, 12 * s, 0, 0);
      set(p, LHip, -95 * s, 0, 10 * s);
      set(p, RHip, -95 * s, 0, -10 * s);
      set(p, LKnee, 110 * s, 0, 0);
      set(p, RKnee, 110 * s, 0, 0);
      set(p, LAnkle, -20 * s, 0, 0);
      set(p, RAnkle, -20 * s, 0, 0);
      set(p, Spine1, 10 * s, 0, 0);
      arms(p, arm_down * (1 - s), arm_down * (1 - s), 60 * s, 60 * s);
    } else if (name == "turn") {
      const double yaw = (t * 2 - 1) * jit(90, 0.3);
      set(p, Pelvis, 0, yaw, 0);
      set(p, Spine2, 0, 0.15 * yaw, 0);
      set(p, Spine3, 0, 0.15 * yaw, 0);
      arms(p, arm_down, arm_down, 10 * std::sin(6 * t), -10 * std::sin(6 * t));
    } else if (name == "leg-lift") {
      const double s = std::sin(3.14159265358979 * t);
      const bool left = U(rng) < 0.5;
      set(p, left ? LHip : RHip, -jit(65, 0.25) * s, 0, 0);
      set(p, left ? LKnee : RKnee, jit(60, 0.4) * s, 0, 0);
      arms(p, arm_down * 0.8, arm_down * 0.8);
    } else if (name == "a-t") {
      const double down = 0.5 * (1 - std::cos(2 * 3.14159265358979 * t)) * jit(50, 0.2);
      arms(p, down, down);
    } else if (name == "random") {
      // A random walk through the joint-limit box: each key moves part of the
      // way towards a fresh random pose (convex steps stay within the limits).
      SequencePose r = random_pose(rng, 1.0);
      if (!out.empty()) {
        const float a = 0.4f;
        for (int c = 0; c < 72; ++c) r.pose[c] = out.back().pose[c] + a * (r.pose[c] - out.back().pose[c]);
      } else {
        // Start from hanging arms rather than anywhere in the box.
        std::array<float, 72> base{};
        arms(base, arm_down, arm_down);
        for (int c = 0; c < 72; ++c) r.pose[c] = base[c] + 0.4f * (r.pose[c] - base[c]);
      }
      r.standing = is_standing(r.pose);
      out.push_back(r);
      continue;
    } else {
      throw_error("pose sequence '" + name + "'", "unknown (expected walk, arm-raise, squat, turn, leg-lift, a-t, random)");
    }
    SequencePose s;
    s.pose = p;
    s.standing = is_standing(p);
    out.push_back(s);
  }
  return out;
}

}  // namespace pd
