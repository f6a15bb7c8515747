// Pose sequences (core/body/pose_sequence.h): AMASS-style .npz written in the test with the
// project's npz writer (float64 and float32, SMPL+H 156 and SMPL 72 columns, broken files), the
// app's JSON and its round trip, preset sequences, subsampling.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/body/pose_sequence.h"
#include "core/io/npz.h"
#include "core/util/files.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

using pd_test::error_of;
using pd_test::has;

namespace {

// An AMASS-like archive: poses (n, cols) with value (f, c) = 0.001 * (c + 1) + 0.01 * f (the
// root orientation (pi/2, 0, 0): AMASS's Y-up body stood in its Z-up world), trans (n, 3),
// betas (16), mocap_framerate 120, plus AMASS's other keys.
pd::NpzArchive amass(int n, int cols, bool f64) {
  std::vector<double> poses(static_cast<size_t>(n) * cols), trans(static_cast<size_t>(n) * 3), betas(16);
  for (int f = 0; f < n; ++f) {
    for (int c = 0; c < cols; ++c) poses[f * cols + c] = 0.001 * (c + 1) + 0.01 * f;
    poses[f * cols + 0] = M_PI / 2;
    poses[f * cols + 1] = poses[f * cols + 2] = 0.0;
    trans[f * 3 + 0] = 0.1 * f;
    trans[f * 3 + 1] = 2.0;
    trans[f * 3 + 2] = 0.9;
  }
  for (int b = 0; b < 16; ++b) betas[b] = 0.1 * (b + 1);
  auto arr = [&](const std::vector<double>& v, std::vector<int64_t> shape) {
    if (f64) return pd::NpyArray::from_doubles(v, shape);
    return pd::NpyArray::from_floats(std::vector<float>(v.begin(), v.end()), shape);
  };
  pd::NpzArchive a;
  a["poses"] = arr(poses, {n, cols});
  a["trans"] = arr(trans, {n, 3});
  a["betas"] = arr(betas, {16});
  a["mocap_framerate"] = pd::NpyArray::from_doubles({120.0}, {});
  a["dmpls"] = arr(std::vector<double>(static_cast<size_t>(n) * 8, 0.0), {n, 8});
  return a;
}

std::string write(const TempDir& d, const std::string& name, const pd::NpzArchive& a) {
  const std::string p = (d.dir / name).string();
  pd::write_npz(p, a);
  return p;
}

void write_text(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

}  // namespace

TEST(PoseSequenceNpz, ReadsSmplHFloat64AndFloat32) {
  TempDir d("pd_seq_npz");
  for (bool f64 : {true, false}) {
    const std::string p = write(d, f64 ? "a64.npz" : "a32.npz", amass(5, 156, f64));
    const pd::PoseSequence s = pd::load_pose_sequence(p);
    ASSERT_EQ(s.frames.size(), 5u);
    EXPECT_DOUBLE_EQ(s.fps, 120.0);
    for (int f = 0; f < 5; ++f) {
      const pd::BodyParams& b = s.frames[f];
      // Joints 1..21 as in the file; SMPL's hand joints 22/23 zero (SMPL+H's fingers are dropped).
      for (int c = 3; c < 66; ++c) EXPECT_NEAR(b.pose[c], 0.001 * (c + 1) + 0.01 * f, 1e-6) << c;
      for (int c = 66; c < 72; ++c) EXPECT_EQ(b.pose[c], 0.0f);
      // Z-up -> Y-up: the stood-up root becomes the identity, trans (x, y, z) -> (x, z, -y).
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(b.pose[c], 0.0, 1e-6);
      EXPECT_NEAR(b.trans[0], 0.1 * f, 1e-6);
      EXPECT_NEAR(b.trans[1], 0.9, 1e-6);
      EXPECT_NEAR(b.trans[2], -2.0, 1e-6);
      for (int k = 0; k < 10; ++k) EXPECT_NEAR(b.betas[k], 0.1 * (k + 1), 1e-6);  // first 10 of 16
    }
  }
}

TEST(PoseSequenceNpz, ReadsSmpl72ColumnsWithTheHands) {
  TempDir d("pd_seq_npz72");
  pd::NpzArchive a = amass(3, 72, true);
  a.erase("mocap_framerate");
  a["mocap_frame_rate"] = pd::NpyArray::from_floats({60.0f}, {1});
  a["betas"] = pd::NpyArray::from_doubles(std::vector<double>(10, 0.5), {1, 10});
  const pd::PoseSequence s = pd::load_pose_sequence(write(d, "a.npz", a));
  ASSERT_EQ(s.frames.size(), 3u);
  EXPECT_DOUBLE_EQ(s.fps, 60.0);
  EXPECT_NEAR(s.frames[2].pose[70], 0.071 + 0.02, 1e-6);  // the hands are kept from 72 columns
  EXPECT_FLOAT_EQ(s.frames[0].betas[9], 0.5f);
}

TEST(PoseSequenceNpz, ReadsRootOrientAndPoseBody) {
  TempDir d("pd_seq_npzrb");
  pd::NpzArchive a;
  a["root_orient"] = pd::NpyArray::from_doubles({0, 0, 0, 0, 0, 0}, {2, 3});
  std::vector<double> body(126, 0.25);
  a["pose_body"] = pd::NpyArray::from_doubles(body, {2, 63});
  const pd::PoseSequence s = pd::load_pose_sequence(write(d, "a.npz", a));
  ASSERT_EQ(s.frames.size(), 2u);
  EXPECT_DOUBLE_EQ(s.fps, 30.0);  // no frame rate stored: 30
  EXPECT_FLOAT_EQ(s.frames[1].pose[3], 0.25f);
  EXPECT_FLOAT_EQ(s.frames[1].pose[65], 0.25f);
  EXPECT_FLOAT_EQ(s.frames[1].pose[66], 0.0f);
}

TEST(PoseSequenceNpz, BrokenFilesAreClearErrors) {
  TempDir d("pd_seq_npzbad");
  {  // a NaN in poses (float64)
    pd::NpzArchive a = amass(4, 156, true);
    std::vector<double> v(4 * 156, 0.0);
    v[2 * 156 + 7] = std::numeric_limits<double>::quiet_NaN();
    a["poses"] = pd::NpyArray::from_doubles(v, {4, 156});
    const std::string p = write(d, "nan.npz", a);
    const std::string e = error_of([&] { pd::load_pose_sequence(p); });
    EXPECT_TRUE(has(e, p) && has(e, "key 'poses'") && has(e, "value 319 is NaN")) << e;
  }
  {  // a float64 beyond float range
    pd::NpzArchive a = amass(2, 72, true);
    a["trans"] = pd::NpyArray::from_doubles({0, 0, 0, 1e300, 0, 0}, {2, 3});
    const std::string e = error_of([&] { pd::load_pose_sequence(write(d, "big.npz", a)); });
    EXPECT_TRUE(has(e, "key 'trans'") && has(e, "value 3")) << e;
  }
  {  // poses of a wrong width
    pd::NpzArchive a = amass(3, 75, true);
    const std::string e = error_of([&] { pd::load_pose_sequence(write(d, "w.npz", a)); });
    EXPECT_TRUE(has(e, "key 'poses'") && has(e, "(3, 75)") && has(e, "(N, 156)")) << e;
  }
  {  // trans with another frame count
    pd::NpzArchive a = amass(3, 156, false);
    a["trans"] = pd::NpyArray::from_floats(std::vector<float>(6, 0.0f), {2, 3});
    const std::string e = error_of([&] { pd::load_pose_sequence(write(d, "t.npz", a)); });
    EXPECT_TRUE(has(e, "key 'trans'") && has(e, "2 frames")) << e;
  }
  {  // no poses
    pd::NpzArchive a = amass(3, 156, false);
    a.erase("poses");
    const std::string p = write(d, "np.npz", a);
    const std::string e = error_of([&] { pd::load_pose_sequence(p); });
    EXPECT_TRUE(has(e, p) && has(e, "no key 'poses'")) << e;
  }
  {  // zero frames; integer poses; an impossible frame rate
    pd::NpzArchive a = amass(1, 72, true);
    a["poses"] = pd::NpyArray::from_doubles({}, {0, 72});
    a["trans"] = pd::NpyArray::from_doubles({}, {0, 3});
    EXPECT_TRUE(has(error_of([&] { pd::load_pose_sequence(write(d, "z.npz", a)); }), "no frames"));
    a = amass(1, 72, true);
    a["poses"] = pd::NpyArray::from_ints(std::vector<int64_t>(72, 0), {1, 72});
    EXPECT_TRUE(has(error_of([&] { pd::load_pose_sequence(write(d, "i.npz", a)); }), "float32 or float64"));
    a = amass(1, 72, true);
    a["mocap_framerate"] = pd::NpyArray::from_doubles({-5.0}, {});
    EXPECT_TRUE(has(error_of([&] { pd::load_pose_sequence(write(d, "r.npz", a)); }), "key 'mocap_framerate'"));
  }
  {  // more frames than the limit: refused from the shape, before the values are converted
    pd::NpzArchive a;
    a["poses"] = pd::NpyArray::from_floats(std::vector<float>((pd::kMaxPoseSequenceFrames + 1) * 66, 0.0f),
                                           {pd::kMaxPoseSequenceFrames + 1, 66});
    const std::string e = error_of([&] { pd::load_pose_sequence(write(d, "long.npz", a)); });
    EXPECT_TRUE(has(e, "more than the 100000")) << e;
  }
}

TEST(PoseSequenceJson, RoundTripIsExact) {
  TempDir d("pd_seq_json");
  pd::PoseSequence s;
  s.fps = 24;
  for (int f = 0; f < 4; ++f) {
    pd::BodyParams p;
    for (int c = 0; c < 72; ++c) p.pose[c] = std::sin(0.37f * c + f) * 0.9f;
    p.trans = {0.1f * f, 0.3f, -1.0f / 3.0f};
    for (int k = 0; k < 10; ++k) p.betas[k] = 0.2f * k - 1.0f;
    if (f == 3) p.betas[0] = 2.5f;  // one frame with its own shape
    s.frames.push_back(p);
  }
  const std::string path = (d.dir / "seq.json").string();
  pd::save_pose_sequence(path, s);
  const pd::PoseSequence r = pd::load_pose_sequence(path);
  ASSERT_EQ(r.frames.size(), s.frames.size());
  EXPECT_DOUBLE_EQ(r.fps, 24.0);
  for (size_t f = 0; f < s.frames.size(); ++f) {
    EXPECT_EQ(r.frames[f].pose, s.frames[f].pose) << f;
    EXPECT_EQ(r.frames[f].trans, s.frames[f].trans) << f;
    EXPECT_EQ(r.frames[f].betas, s.frames[f].betas) << f;
  }
  const std::string text = pd::read_file(path);
  EXPECT_TRUE(has(text, "\"version\": 1"));
  EXPECT_EQ(text.find("\"betas\"", text.find("\"frames\"")), text.rfind("\"betas\""));  // only frame 3 has its own
  // A hand-written file: trans and betas optional, the sequence's betas on every frame.
  write_text(path, R"({"version": 1, "fps": 10, "betas": [1, 2], "frames": [{"pose": [)" + std::string(71 * 2, ' ') +
                       "]}]}");
  EXPECT_TRUE(has(error_of([&] { pd::load_pose_sequence(path); }), "frames[0].pose"));
  std::string zeros;
  for (int i = 0; i < 72; ++i) zeros += i ? ",0" : "0";
  write_text(path, R"({"fps": 10, "betas": [1, 2], "frames": [{"pose": [)" + zeros + "]}]}");
  const pd::PoseSequence h = pd::load_pose_sequence(path);
  ASSERT_EQ(h.frames.size(), 1u);
  EXPECT_EQ(h.frames[0].betas[1], 2.0f);
  EXPECT_EQ(h.frames[0].trans[2], 0.0f);
}

TEST(PoseSequenceJson, BrokenFilesAreClearErrors) {
  TempDir d("pd_seq_jsonbad");
  const std::string p = (d.dir / "s.json").string();
  std::string pose;
  for (int i = 0; i < 72; ++i) pose += i ? ",0.1" : "0.1";
  auto err = [&](const std::string& text) {
    write_text(p, text);
    return error_of([&] { pd::load_pose_sequence(p); });
  };
  EXPECT_TRUE(has(err("{\"frames\": [{\"pose\": [" + pose + "], \"trans\": [0, 1e39, 0]}]}"), "frames[0].trans"));
  EXPECT_TRUE(has(err("{\"frames\": [{\"pose\": [" + pose + "], \"trans\": [0, 1]}]}"), "3 numbers"));
  EXPECT_TRUE(has(err("{\"frames\": []}"), "no frames"));
  EXPECT_TRUE(has(err("{\"version\": 2, \"frames\": []}"), "key 'version'"));
  EXPECT_TRUE(has(err("{\"fps\": 0, \"frames\": [{\"pose\": [" + pose + "]}]}"), "key 'fps'"));
  EXPECT_TRUE(has(err("{\"betas\": [1,2,3,4,5,6,7,8,9,10,11], \"frames\": [{\"pose\": [" + pose + "]}]}"), "key 'betas'"));
  EXPECT_TRUE(has(err("{\"pose\": [" + pose + "]}"), "\"frames\" array"));
  EXPECT_TRUE(has(err("{\"frames\": [{\"pose\": [" + pose + "]}"), "not valid JSON"));
  const std::string e = err("[1, 2]");
  EXPECT_TRUE(has(e, p)) << e;
  // Saving refuses what loading would refuse.
  pd::PoseSequence s;
  EXPECT_TRUE(has(error_of([&] { pd::save_pose_sequence(p, s); }), "no frames"));
  s.frames.resize(1);
  s.frames[0].trans[1] = NAN;
  EXPECT_TRUE(has(error_of([&] { pd::save_pose_sequence(p, s); }), "frame 0"));
  s.frames[0].trans[1] = 0;
  s.fps = 0;
  EXPECT_TRUE(has(error_of([&] { pd::save_pose_sequence(p, s); }), "fps"));
}

TEST(PoseSequencePreset, LoopsThroughThePresetsAlongTheShortArc) {
  const pd::BodyParams walk = pd::pose_preset("walk");
  const pd::PoseSequence s = pd::pose_sequence_preset({"t-pose", "walk"}, 8, 24);
  ASSERT_EQ(s.frames.size(), 8u);
  EXPECT_DOUBLE_EQ(s.fps, 24.0);
  for (int c = 0; c < 72; ++c) {
    EXPECT_NEAR(s.frames[0].pose[c], 0.0f, 1e-6);
    EXPECT_NEAR(s.frames[4].pose[c], walk.pose[c], 1e-5);  // frame 4 of 8 = the second key
    // Half way between the T-pose and a single-axis joint rotation: half the angle.
  }
  const int l_hip_x = 1 * 3 + 0;
  EXPECT_NEAR(s.frames[2].pose[l_hip_x], 0.5f * walk.pose[l_hip_x], 1e-5);
  EXPECT_NEAR(s.frames[6].pose[l_hip_x], 0.5f * walk.pose[l_hip_x], 1e-5);  // and back
  EXPECT_FALSE(error_of([] { pd::pose_sequence_preset({"t-pose", "nope"}, 8); }).empty());
  EXPECT_FALSE(error_of([] { pd::pose_sequence_preset({"t-pose"}, 0); }).empty());

  const pd::PoseSequence h = pd::subsample(s, 3);
  ASSERT_EQ(h.frames.size(), 3u);  // frames 0, 3, 6
  EXPECT_DOUBLE_EQ(h.fps, 8.0);
  EXPECT_EQ(h.frames[2].pose, s.frames[6].pose);
}
