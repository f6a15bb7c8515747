// BVH parsing, forward kinematics and the retargeting onto the body's 24 joints (core/io/mocap.h),
// on BVH files written by the tests: a T-pose skeleton built on a hand-made body rest skeleton,
// with known joint rotations per frame.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <filesystem>
#include <sstream>

#include "core/io/mocap.h"
#include "core/util/files.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// A body rest skeleton (metres, SMPL order, +Y up, facing +Z, left = +X, T-pose).
std::array<double, 72> rest_joints() {
  const double j[24][3] = {
      {0, 0.93, 0},       {0.09, 0.85, 0},    {-0.09, 0.85, 0},   {0, 1.03, -0.01},  {0.09, 0.48, 0},
      {-0.09, 0.48, 0},   {0, 1.16, 0},       {0.09, 0.08, -0.02}, {-0.09, 0.08, -0.02}, {0, 1.24, 0.01},
      {0.09, 0.02, 0.11}, {-0.09, 0.02, 0.11}, {0, 1.45, 0},      {0.07, 1.38, 0},    {-0.07, 1.38, 0},
      {0, 1.55, 0.02},    {0.18, 1.41, 0},    {-0.18, 1.41, 0},   {0.46, 1.41, 0},    {-0.46, 1.41, 0},
      {0.71, 1.41, 0},    {-0.71, 1.41, 0},   {0.80, 1.41, 0},    {-0.80, 1.41, 0}};
  std::array<double, 72> r{};
  for (int i = 0; i < 24; ++i)
    for (int a = 0; a < 3; ++a) r[3 * i + a] = j[i][a];
  return r;
}

// A CMU-named BVH skeleton whose rest (zero channels) places its joints on `rest` (in cm), and
// the channel values per frame: {joint name, Zrot, Yrot, Xrot} in degrees (file order Z Y X).
struct Rot {
  std::string joint;
  double z = 0, y = 0, x = 0;
};
std::string make_bvh(const std::array<double, 72>& rest, const std::vector<std::vector<Rot>>& frames) {
  struct J {
    const char* name;
    int parent;    // index into this table
    int body;      // body joint whose position it sits on (-1: `pos`)
    double pos[3];
  };
  const std::vector<J> joints = {
      {"Hips", -1, 0, {}},          {"LeftUpLeg", 0, 1, {}},      {"LeftLeg", 1, 4, {}},
      {"LeftFoot", 2, 7, {}},       {"LeftToeBase", 3, 10, {}},   {"RightUpLeg", 0, 2, {}},
      {"RightLeg", 5, 5, {}},       {"RightFoot", 6, 8, {}},      {"RightToeBase", 7, 11, {}},
      {"Spine", 0, 3, {}},          {"Spine1", 9, 6, {}},         {"Spine2", 10, 9, {}},
      {"Neck", 11, 12, {}},         {"Head", 12, 15, {}},         {"LeftShoulder", 11, 13, {}},
      {"LeftArm", 14, 16, {}},      {"LeftForeArm", 15, 18, {}},  {"LeftHand", 16, 20, {}},
      {"LeftHandIndex1", 17, 22, {}}, {"RightShoulder", 11, 14, {}}, {"RightArm", 19, 17, {}},
      {"RightForeArm", 20, 19, {}}, {"RightHand", 21, 21, {}},    {"RightHandIndex1", 22, 23, {}}};
  auto p = [&](int i, int a) { return 100.0 * rest[3 * joints[i].body + a]; };
  std::ostringstream s;
  s << "HIERARCHY\n";
  std::vector<int> order;
  std::function<void(int, int)> emit = [&](int i, int depth) {
    std::string ind(depth, '\t');
    s << ind << (i == 0 ? "ROOT " : "JOINT ") << joints[i].name << "\n" << ind << "{\n";
    double off[3];
    for (int a = 0; a < 3; ++a) off[a] = i == 0 ? p(0, a) : p(i, a) - p(joints[i].parent, a);
    s << ind << "\tOFFSET " << off[0] << " " << off[1] << " " << off[2] << "\n";
    s << ind << "\tCHANNELS " << (i == 0 ? "6 Xposition Yposition Zposition " : "3 ") << "Zrotation Yrotation Xrotation\n";
    order.push_back(i);
    bool child = false;
    for (size_t c = 0; c < joints.size(); ++c)
      if (joints[c].parent == i) {
        emit(int(c), depth + 1);
        child = true;
      }
    if (!child) s << ind << "\tEnd Site\n" << ind << "\t{\n" << ind << "\t\tOFFSET 0 0 5\n" << ind << "\t}\n";
    s << ind << "}\n";
  };
  emit(0, 0);
  s << "MOTION\nFrames: " << frames.size() << "\nFrame Time: 0.0083333\n";
  for (const auto& f : frames) {
    for (int i : order) {
      Rot r{joints[i].name};
      for (const auto& x : f)
        if (x.joint == joints[i].name) r = x;
      if (i == 0) s << "0 0 0 ";
      s << r.z << " " << r.y << " " << r.x << " ";
    }
    s << "\n";
  }
  return s.str();
}

void expect_joint(const std::array<float, 72>& pose, int j, double x, double y, double z, double tol_deg, const char* what) {
  EXPECT_NEAR(pose[3 * j] / kDeg, x, tol_deg) << what << " joint " << j << " x";
  EXPECT_NEAR(pose[3 * j + 1] / kDeg, y, tol_deg) << what << " joint " << j << " y";
  EXPECT_NEAR(pose[3 * j + 2] / kDeg, z, tol_deg) << what << " joint " << j << " z";
}

}  // namespace

TEST(Mocap, ParsesHierarchyAndPosesByForwardKinematics) {
  const auto rest = rest_joints();
  pd::BvhMotion m = pd::parse_bvh(make_bvh(rest, {{}, {{"LeftLeg", 0, 0, 90}}}), "mem.bvh");
  EXPECT_EQ(m.frames, 2);
  EXPECT_NEAR(m.frame_time, 0.0083333, 1e-9);
  EXPECT_EQ(m.num_channels, 6 + 3 * 23);
  std::vector<double> P;
  pd::bvh_pose(m, 0, &P);
  int knee = -1, ankle = -1;
  for (size_t i = 0; i < m.joints.size(); ++i) {
    if (m.joints[i].name == "LeftLeg") knee = int(i);
    if (m.joints[i].name == "LeftFoot") ankle = int(i);
  }
  ASSERT_GE(knee, 0);
  ASSERT_GE(ankle, 0);
  EXPECT_NEAR(P[3 * ankle + 1], 100 * rest[3 * 7 + 1], 1e-6);
  // Frame 1: the knee turned 90 degrees about X: the shin offset (0, oy, oz) becomes (0, -oz, oy).
  pd::bvh_pose(m, 1, &P);
  const double oy = 100 * (rest[3 * 7 + 1] - rest[3 * 4 + 1]), oz = 100 * (rest[3 * 7 + 2] - rest[3 * 4 + 2]);
  EXPECT_NEAR(P[3 * ankle] - P[3 * knee], 0.0, 1e-3);
  EXPECT_NEAR(P[3 * ankle + 1] - P[3 * knee + 1], -oz, 1e-3);
  EXPECT_NEAR(P[3 * ankle + 2] - P[3 * knee + 2], oy, 1e-3);
}

TEST(Mocap, RetargetRecoversKnownJointAngles) {
  const auto rest = rest_joints();
  std::vector<std::vector<Rot>> frames = {
      {},                                                    // rest: all zero
      {{"LeftLeg", 0, 0, 60}},                               // left knee flexed 60 degrees
      {{"LeftForeArm", 0, -90, 0}, {"RightForeArm", 0, 45, 0}},  // elbows bent forward
      {{"Hips", 0, 90, 0}, {"LeftUpLeg", 0, 0, -45}},        // turned to face +X, left hip flexed
      {{"Spine", 0, 0, 20}},                                 // lower back bent forward
      {{"LeftArm", -80, 0, 0}, {"LeftForeArm", 0, -70, 0}},  // arm down, elbow bent: hinge from the bend
  };
  pd::BvhMotion m = pd::parse_bvh(make_bvh(rest, frames), "mem.bvh");
  pd::MocapRetargetOptions opt;
  opt.stride = 1;
  pd::MocapPoses out = pd::retarget_bvh(m, rest, opt, "mem.bvh");
  ASSERT_EQ(out.poses.size(), frames.size());
  EXPECT_NEAR(out.fps, 1.0 / 0.0083333, 1e-3);
  for (int j = 0; j < 24; ++j) expect_joint(out.poses[0], j, 0, 0, 0, 0.5, "rest");
  expect_joint(out.poses[1], 4, 60, 0, 0, 1.0, "knee");
  expect_joint(out.poses[1], 1, 0, 0, 0, 1.0, "knee frame, hip");
  expect_joint(out.poses[2], 18, 0, -90, 0, 1.0, "left elbow");
  expect_joint(out.poses[2], 19, 0, 45, 0, 1.0, "right elbow");
  expect_joint(out.poses[3], 0, 0, 90, 0, 1.0, "root");
  expect_joint(out.poses[3], 1, -45, 0, 0, 1.0, "left hip");
  expect_joint(out.poses[4], 3, 20, 0, 0, 1.0, "spine1");
  expect_joint(out.poses[4], 6, 0, 0, 0, 1.0, "spine2");
  expect_joint(out.poses[5], 16, 0, 0, -80, 1.5, "left shoulder");
  expect_joint(out.poses[5], 18, 0, -70, 0, 1.5, "left elbow");
  // Unmeasured joints stay at the identity.
  for (int j : pd::kMocapUnmeasuredJoints) expect_joint(out.poses[5], j, 0, 0, 0, 1e-6, "unmeasured");
  // A stride keeps every k-th frame.
  opt.stride = 2;
  out = pd::retarget_bvh(m, rest, opt, "mem.bvh");
  ASSERT_EQ(out.poses.size(), 3u);
  expect_joint(out.poses[1], 18, 0, -90, 0, 1.0, "stride 2, frame 2");
}

TEST(Mocap, TorsoCalibrationRemovesAConstantStandingBend) {
  const auto rest = rest_joints();
  // Every frame carries the same 15-degree lower-back bend (a spine of another shape); frames
  // 0-2 stand, frame 3 also flexes the left knee.
  std::vector<std::vector<Rot>> frames = {{{"Spine", 0, 0, 15}}, {{"Spine", 0, 0, 15}}, {{"Spine", 0, 0, 15}},
                                          {{"Spine", 0, 0, 15}, {"LeftLeg", 0, 0, 50}}};
  pd::BvhMotion m = pd::parse_bvh(make_bvh(rest, frames), "mem.bvh");
  pd::MocapRetargetOptions opt;
  opt.stride = 1;
  pd::MocapPoses raw = pd::retarget_bvh(m, rest, opt, "mem.bvh");
  expect_joint(raw.poses[0], 3, 15, 0, 0, 1.0, "raw spine1");
  pd::MocapPoses cal = raw;
  EXPECT_EQ(pd::calibrate_torso(raw, &cal), 3);
  for (int f = 0; f < 4; ++f) expect_joint(cal.poses[f], 3, 0, 0, 0, 0.5, "calibrated spine1");
  expect_joint(cal.poses[3], 4, 50, 0, 0, 1.0, "calibrated frame keeps its knee");
}

TEST(Mocap, PoseFileRoundTripsThroughTheZUpFrame) {
  TempDir dir("mocap_roundtrip");
  pd::MocapPoses mp;
  mp.fps = 12;
  std::array<float, 72> p{};
  p[0] = 0.3f;
  p[1] = 1.2f;
  p[2] = -0.4f;
  p[12] = 0.9f;
  mp.poses = {p, std::array<float, 72>{}};
  mp.trans = {{0.1f, 0.9f, -0.3f}, {0, 0, 0}};
  mp.clip = {0, 1};
  const std::string path = dir.dir.string() + "/poses.npz";
  pd::save_mocap_poses(path, mp);
  pd::MocapPoses back = pd::load_mocap_poses(path);
  ASSERT_EQ(back.poses.size(), 2u);
  EXPECT_DOUBLE_EQ(back.fps, 12);
  for (int k = 0; k < 72; ++k) EXPECT_NEAR(back.poses[0][k], p[k], 1e-5) << k;
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(back.trans[0][a], mp.trans[0][a], 1e-6);
  EXPECT_EQ(back.clip[1], 1);
}

TEST(Mocap, ConvertsAFolderAndNamesBadFiles) {
  TempDir dir("mocap_folder");
  const auto rest = rest_joints();
  std::filesystem::create_directories(dir.dir.string() + "/a/b");
  pd::write_file_atomic(dir.dir.string() + "/a/one.bvh", make_bvh(rest, {{}, {{"LeftLeg", 0, 0, 30}}, {}, {}}));
  pd::write_file_atomic(dir.dir.string() + "/a/b/two.bvh", make_bvh(rest, {{{"RightLeg", 0, 0, 40}}, {}}));
  pd::MocapRetargetOptions opt;
  opt.stride = 2;
  std::vector<std::string> sources;
  pd::MocapPoses all = pd::convert_mocap({dir.dir.string() + "/a"}, rest, opt, &sources);
  ASSERT_EQ(all.poses.size(), 3u);  // 2 + 1
  EXPECT_EQ(all.clip, (std::vector<int>{0, 1, 1}));  // sorted by path: a/b/two.bvh, a/one.bvh
  expect_joint(all.poses[0], 5, 40, 0, 0, 1.0, "two.bvh frame 0");
  EXPECT_EQ(sources.size(), 3u);  // two files + the calibration line

  // Malformed files: the error names the file and what is wrong.
  std::string good = make_bvh(rest, {{}, {}});
  pd::write_file_atomic(dir.dir.string() + "/short.bvh", good.substr(0, good.size() - 40));
  EXPECT_NE(pd_test::error_of([&] { pd::load_bvh(dir.dir.string() + "/short.bvh"); }).find("short.bvh"), std::string::npos);
  std::string bad = good;
  bad.replace(bad.find("Zrotation"), 9, "Wrotation");
  EXPECT_NE(pd_test::error_of([&] { pd::parse_bvh(bad, "bad.bvh"); }).find("unknown channel 'Wrotation'"), std::string::npos);
  std::string nolegs = good;
  for (size_t at; (at = nolegs.find("LeftLeg")) != std::string::npos;) nolegs.replace(at, 7, "LeftXyz");
  EXPECT_NE(pd_test::error_of([&] { pd::retarget_bvh(pd::parse_bvh(nolegs, "x.bvh"), rest, opt, "x.bvh"); })
                .find("no joint for the left knee"),
            std::string::npos);
  EXPECT_NE(pd_test::error_of([&] { pd::convert_mocap({dir.dir.string() + "/none"}, rest, opt); }).find("no such file"),
            std::string::npos);
}
