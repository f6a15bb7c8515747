// The session export end to end: PLY, OBJ and glb written, read back (core/io/ply.h, obj.h,
// tinygltf) and checked for counts and bounds; atomic writes; the CLI; the Khronos validator.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include "core/body/body.h"
#include "core/body/pose_sequence.h"
#include "core/drape/model_file.h"
#include "core/export/export.h"
#include "core/export/gltf_export.h"
#include "core/export/outfit_mesh.h"
#include "core/export/point_colors.h"
#include "core/export/point_normals.h"
#include "core/fit/fit_session.h"
#include "core/fit/outfit_drape.h"
#include "core/io/obj.h"
#include "core/io/ply.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;
using pd_test::error_of;
using pd_test::has;

namespace {

// A session folder as `fit` writes it, without running the fit: the default body in the a-pose,
// a training outfit's code of the shipped draping model, its points draped.
std::string make_session(const std::string& dir) {
  pd::FitSession s;
  s.inputs.image = "/nonexistent/photo.png";
  s.image_width = s.image_height = 512;
  s.crop.scale = 1.0;
  s.crop.size = 512;
  s.camera = s.camera_original = pd::Camera::front_view(512, 512);
  s.body = pd::pose_preset("a-pose");
  s.body.betas[0] = 0.5f;
  s.body_path = pd::default_body_path();
  s.model_source = pd::default_drape_model_path();
  pd::DrapeModel m = pd::load_drape_model(s.model_source);
  auto c = m.codes[0].contiguous();
  s.code.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  pd::Body body(s.body_path);
  s.points = pd::drape_outfit(pd::load_outfit_model(s.model_source, s.body_path), body, s.body, s.code);
  pd::save_session(dir, s);
  return m.outfit_classes[0];
}

struct Bounds {
  float lo[3] = {1e9f, 1e9f, 1e9f}, hi[3] = {-1e9f, -1e9f, -1e9f};
  void add(const float* p) {
    for (int d = 0; d < 3; ++d) lo[d] = std::min(lo[d], p[d]), hi[d] = std::max(hi[d], p[d]);
  }
};

// A clothed person's points in the body frame (the pelvis near the origin, +Y up): within 1 m
// sideways and front to back, from the feet (-1.6 m) to above the head (+1 m), at least 20 cm tall.
void expect_person_sized(const std::vector<float>& p) {
  Bounds b;
  for (size_t i = 0; i < p.size() / 3; ++i) b.add(&p[3 * i]);
  for (int d : {0, 2}) {
    EXPECT_GT(b.lo[d], -1.0f);
    EXPECT_LT(b.hi[d], 1.0f);
  }
  EXPECT_GT(b.lo[1], -1.6f);
  EXPECT_LT(b.hi[1], 1.0f);
  EXPECT_GT(b.hi[1] - b.lo[1], 0.2f);
}

const float* accessor_floats(const tinygltf::Model& m, int index) {
  const tinygltf::Accessor& a = m.accessors.at(index);
  const tinygltf::BufferView& v = m.bufferViews.at(a.bufferView);
  return reinterpret_cast<const float*>(m.buffers.at(v.buffer).data.data() + v.byteOffset + a.byteOffset);
}

std::string validator_script() { return std::string(PD_SOURCE_DIR) + "/tests/core/export/validate_gltf.js"; }

// The validator's report of a file, or "" when node or gltf-validator are missing.
std::string validate(const std::string& path, bool* ran) {
  int rc = 0;
  const std::string out = pd_test::run_shell("node " + validator_script() + " " + path, &rc);
  *ran = rc != 3 && rc != 127;  // 3: gltf-validator not installed, 127: no node
  return out;
}

class ExportSession : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("pd_export");
    session_ = (dir_->dir / "session").string();
    class_ = make_session(session_);
  }
  static void TearDownTestSuite() { delete dir_; }
  static TempDir* dir_;
  static std::string session_, class_;
  std::string out(const std::string& name) const { return (dir_->dir / name).string(); }
};
TempDir* ExportSession::dir_ = nullptr;
std::string ExportSession::session_, ExportSession::class_;

}  // namespace

TEST_F(ExportSession, PlyHasPointsNormalsAndTheClassColour) {
  pd::ExportOptions o;
  o.session = session_;
  o.format = pd::ExportFormat::Ply;
  o.out = out("outfit.ply");
  const nlohmann::json j = pd::export_session(o);
  EXPECT_EQ(j["colors"], "class:" + class_);
  const pd::PlyCloud c = pd::read_ply(o.out);
  ASSERT_EQ(c.size(), 8192u);
  ASSERT_EQ(c.normals.size(), c.points.size());
  ASSERT_EQ(c.rgb.size(), c.points.size());
  expect_person_sized(c.points);
  const auto rgb = pd::outfit_class_color(class_);
  for (size_t i = 0; i < c.size(); ++i) {
    const float* n = &c.normals[3 * i];
    EXPECT_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0f, 1e-4f);
    for (int k = 0; k < 3; ++k) ASSERT_EQ(c.rgb[3 * i + k], rgb[k]);
  }
  // The points are the session's outfit on its own pose.
  const pd::FitSession s = pd::load_session(session_);
  for (size_t i = 0; i < c.points.size(); ++i) ASSERT_NEAR(c.points[i], s.points[i], 1e-4f);
  // Normals point away from the body: mostly away from the body's vertical axis through the points' centre.
  double cx = 0, cz = 0;
  for (size_t i = 0; i < c.size(); ++i) cx += c.points[3 * i] / c.size(), cz += c.points[3 * i + 2] / c.size();
  size_t outward = 0;
  for (size_t i = 0; i < c.size(); ++i)
    outward += (c.points[3 * i] - cx) * c.normals[3 * i] + (c.points[3 * i + 2] - cz) * c.normals[3 * i + 2] > 0;
  EXPECT_GT(outward, c.size() * 8 / 10);
}

TEST_F(ExportSession, ObjMeshLiesOnThePoints) {
  if (!pd::poisson_available()) GTEST_SKIP() << "built without CGAL";
  pd::ExportOptions o;
  o.session = session_;
  o.format = pd::ExportFormat::Obj;
  o.out = out("outfit.obj");
  const nlohmann::json j = pd::export_session(o);
  const pd::TriMesh m = pd::read_obj(o.out);
  EXPECT_EQ(m.num_faces(), j["mesh_faces"].get<int>());
  EXPECT_GT(m.num_faces(), 1000);
  expect_person_sized(m.vertices);
  // Every triangle is near the outfit points (the density trim: its centroid within
  // trim_spacings mean spacings), its vertices within a triangle's size of them.
  const pd::FitSession s = pd::load_session(session_);
  pd::PointIndex index(s.points);
  const float trim = float(pd::OutfitMeshOptions{}.trim_spacings * pd::mean_spacing(s.points, 6)) + 1e-4f;
  EXPECT_LT(trim, 0.1f);
  for (int f = 0; f < m.num_faces(); ++f) {
    float c[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) c[d] += m.vertices[3 * m.faces[3 * f + k] + d] / 3;
    ASSERT_LE(index.nearest_dist2(c), trim * trim) << f;
  }
  for (int v = 0; v < m.num_vertices(); ++v) ASSERT_LT(index.nearest_dist2(&m.vertices[3 * v]), 0.12f * 0.12f);
}

TEST_F(ExportSession, GlbAnimationReadsBackWithSkinAndMorphTargets) {
  const int frames = 4;
  pd::ExportOptions o;
  o.session = session_;
  o.format = pd::ExportFormat::Glb;
  o.out = out("outfit.glb");
  o.frames = pd::export_pose_frames(pd::load_session(session_).body, "walk", frames);
  o.fps = 8;
  const nlohmann::json j = pd::export_session(o);
  EXPECT_EQ(j["frames"], frames);

  tinygltf::Model m;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&m, &err, &warn, o.out)) << err;
  const bool with_mesh = pd::poisson_available();
  ASSERT_EQ(m.nodes.size(), size_t(pd::kNumJoints + 2 + (with_mesh ? 1 : 0)));
  ASSERT_EQ(m.skins.size(), 1u);
  EXPECT_EQ(m.skins[0].joints.size(), size_t(pd::kNumJoints));
  const pd::Body body(pd::default_body_path());
  // Body: V vertices, skinned, 4 weights summing to 1; inverse bind matrices = -rest joints.
  const tinygltf::Mesh& bm = m.meshes.at(m.nodes[pd::kNumJoints].mesh);
  const tinygltf::Primitive& bp = bm.primitives.at(0);
  EXPECT_EQ(m.accessors[bp.attributes.at("POSITION")].count, size_t(body.num_vertices()));
  EXPECT_EQ(m.accessors[bp.indices].count, body.faces().size());
  const float* w = accessor_floats(m, bp.attributes.at("WEIGHTS_0"));
  for (int v = 0; v < body.num_vertices(); v += 101) EXPECT_NEAR(w[4 * v] + w[4 * v + 1] + w[4 * v + 2] + w[4 * v + 3], 1.0f, 1e-6f);
  const auto& ibm = m.accessors[m.skins[0].inverseBindMatrices];
  EXPECT_EQ(ibm.count, size_t(pd::kNumJoints));
  const float* M = accessor_floats(m, m.skins[0].inverseBindMatrices);
  // The head's rest joint 40-80 cm above the pelvis' (metres, +Y up).
  EXPECT_GT(M[16 * 15 + 13] - M[13], -0.8f);
  EXPECT_LT(M[16 * 15 + 13] - M[13], -0.4f);
  // Outfit points: 8192 with colours, one morph target per frame after the first.
  const tinygltf::Node& pn = m.nodes[pd::kNumJoints + 1];
  EXPECT_EQ(pn.name, "outfit_points");
  const tinygltf::Primitive& pp = m.meshes.at(pn.mesh).primitives.at(0);
  EXPECT_EQ(pp.mode, TINYGLTF_MODE_POINTS);
  const auto& pos = m.accessors[pp.attributes.at("POSITION")];
  EXPECT_EQ(pos.count, 8192u);
  EXPECT_EQ(m.accessors[pp.attributes.at("COLOR_0")].count, 8192u);
  EXPECT_EQ(pp.targets.size(), size_t(frames - 1));
  ASSERT_EQ(pos.minValues.size(), 3u);
  std::vector<float> pts(accessor_floats(m, pp.attributes.at("POSITION")),
                         accessor_floats(m, pp.attributes.at("POSITION")) + 3 * 8192);
  expect_person_sized(pts);
  for (size_t i = 0; i < pts.size(); ++i) {
    ASSERT_GE(pts[i], pos.minValues[i % 3]);
    ASSERT_LE(pts[i], pos.maxValues[i % 3]);
  }
  // The last frame is the walk: its points moved from the rest pose's.
  const float* last = accessor_floats(m, pp.targets.back().at("POSITION"));
  double moved = 0;
  for (size_t i = 0; i < pts.size(); ++i) moved = std::max(moved, double(std::abs(last[i])));
  EXPECT_GT(moved, 0.05);
  // Animation: 24 rotations + the root translation + one weights channel per outfit node.
  ASSERT_EQ(m.animations.size(), 1u);
  EXPECT_EQ(m.animations[0].channels.size(), size_t(pd::kNumJoints + 1 + (with_mesh ? 2 : 1)));
  const auto& times = m.accessors[m.animations[0].samplers[0].input];
  EXPECT_EQ(times.count, size_t(frames));
  EXPECT_NEAR(times.maxValues[0], (frames - 1) / 8.0, 1e-6);
  if (with_mesh) {
    const tinygltf::Node& mn = m.nodes[pd::kNumJoints + 2];
    EXPECT_EQ(mn.name, "outfit_mesh");
    EXPECT_EQ(m.meshes.at(mn.mesh).primitives.at(0).mode, TINYGLTF_MODE_TRIANGLES);
    EXPECT_EQ(m.meshes.at(mn.mesh).weights.size(), size_t(frames - 1));
  }

  bool ran = false;
  const std::string report = validate(o.out, &ran);
  if (ran) {
    const auto rep = nlohmann::json::parse(report.substr(report.find('{')));
    EXPECT_EQ(rep["issues"]["numErrors"], 0) << report;
    EXPECT_EQ(rep["issues"]["numWarnings"], 0) << report;
    EXPECT_EQ(rep["info"]["animationCount"], 1) << report;
  }
}

TEST_F(ExportSession, KhronosValidatorFindsNoErrorInAStillGlb) {
  pd::ExportOptions o;
  o.session = session_;
  o.format = pd::ExportFormat::Glb;
  o.out = out("still.glb");
  pd::export_session(o);
  bool ran = false;
  const std::string report = validate(o.out, &ran);
  if (!ran)
    GTEST_SKIP() << "the Khronos glTF validator is not installed (packaging/setup-deps.sh: node + npm gltf-validator): "
                 << report;
  const auto rep = nlohmann::json::parse(report.substr(report.find('{')));
  EXPECT_EQ(rep["issues"]["numErrors"], 0) << report;
  EXPECT_GT(rep["info"]["totalVertexCount"].get<int>(), 8192);
  EXPECT_EQ(rep["issues"]["numWarnings"], 0) << report;
  std::cout << "validator: " << rep["issues"]["numErrors"] << " errors, " << rep["issues"]["numWarnings"]
            << " warnings, " << rep["issues"]["numInfos"] << " infos, " << rep["issues"]["numHints"] << " hints\n";
}

TEST_F(ExportSession, AFailingExportLeavesTheOldFileIntact) {
  const std::string path = out("keep.glb");
  std::ofstream(path) << "old contents";
  // A NaN in the scene fails inside the writer, after the scene was assembled.
  pd::GlbScene g;
  const pd::Body body(pd::default_body_path());
  const pd::PosedBody rest = body.pose(pd::BodyParams{});
  g.body.bind_vertices = rest.vertices;
  g.body.faces = body.faces();
  g.body.rest_joints = rest.joints;
  g.body.weights.assign(size_t(body.num_vertices()) * pd::kNumJoints, 1.0f / pd::kNumJoints);
  g.frames = {pd::BodyParams{}};
  g.body.bind_vertices[5] = std::nanf("");
  EXPECT_TRUE(has(error_of([&] { pd::write_glb(path, g); }), "NaN"));
  // An export with a missing appearance fails before writing.
  pd::ExportOptions o;
  o.session = session_;
  o.appearance = out("missing.pt");
  o.format = pd::ExportFormat::Glb;
  o.out = path;
  EXPECT_TRUE(has(error_of([&] { pd::export_session(o); }), "missing.pt"));
  std::ifstream in(path);
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(s, "old contents");
  for (const auto& e : fs::directory_iterator(dir_->dir))
    EXPECT_FALSE(has(e.path().filename().string(), "keep.glb.")) << "left behind: " << e.path();
}

TEST_F(ExportSession, CliExportsAndNamesBadInput) {
  int rc = 0;
  std::string o = pd_test::run_cli("export --session " + session_ + " --pose t-pose --format ply --out " + out("cli.ply"), &rc);
  ASSERT_EQ(rc, 0) << o;
  EXPECT_EQ(pd::read_ply(out("cli.ply")).size(), 8192u);
  o = pd_test::run_cli("export --session " + session_ + " --format fbx --out " + out("x.fbx"), &rc);
  EXPECT_EQ(rc, 1);
  EXPECT_TRUE(has(o, "--format")) << o;
  o = pd_test::run_cli("export --session " + session_ + " --pose no-such-pose --out " + out("x.ply"), &rc);
  EXPECT_EQ(rc, 1);
  EXPECT_TRUE(has(o, "no-such-pose")) << o;
  EXPECT_FALSE(fs::exists(out("x.ply")));
}

TEST_F(ExportSession, CliAnimatesAPoseSequenceFileInTheGlb) {
  // A 3-frame JSON sequence at 12 fps: the glb's animation has 3 keys ending at 2/12 s, and the
  // outfit 2 morph targets.
  const std::string seq = out("walk.json");
  pd::save_pose_sequence(seq, pd::pose_sequence_preset({"a-pose", "walk"}, 3, 12.0));
  int rc = 0;
  std::string o = pd_test::run_cli("export --session " + session_ + " --sequence " + seq + " --out " + out("seq.glb"), &rc);
  ASSERT_EQ(rc, 0) << o;
  tinygltf::Model m;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&m, &err, &warn, out("seq.glb"))) << err;
  ASSERT_EQ(m.animations.size(), 1u);
  const tinygltf::Accessor& times = m.accessors.at(m.animations[0].samplers.at(0).input);
  EXPECT_EQ(times.count, 3u);
  EXPECT_NEAR(times.maxValues.at(0), 2.0 / 12.0, 1e-6);
  // A sequence is an animation: not for a PLY, and not with --pose.
  o = pd_test::run_cli("export --session " + session_ + " --sequence " + seq + " --out " + out("seq.ply"), &rc);
  EXPECT_EQ(rc, 1);
  EXPECT_TRUE(has(o, "--format glb")) << o;
  o = pd_test::run_cli("export --session " + session_ + " --sequence " + seq + " --pose walk --out " + out("x.glb"), &rc);
  EXPECT_NE(rc, 0);
}

TEST(ExportFrames, RampGoesFromRestToThePose) {
  pd::BodyParams fitted;
  fitted.betas[1] = 0.7f;
  fitted.trans = {0.1f, 0.2f, 0.3f};
  const auto f = pd::export_pose_frames(fitted, "walk", 5);
  ASSERT_EQ(f.size(), 5u);
  const pd::BodyParams walk = pd::pose_preset("walk");
  for (size_t i = 0; i < 72; ++i) {
    EXPECT_EQ(f[0].pose[i], 0.0f);
    EXPECT_NEAR(f[4].pose[i], walk.pose[i], 1e-6f);
    EXPECT_NEAR(f[2].pose[i], 0.5f * walk.pose[i], 1e-6f);
  }
  for (const auto& p : f) EXPECT_EQ(p.betas[1], 0.7f);
  EXPECT_EQ(pd::export_pose_frames(fitted, "", 1)[0].trans[2], 0.3f);
  EXPECT_EQ(pd::export_format_of_path("a/b.GLB"), pd::ExportFormat::Glb);
  EXPECT_TRUE(has(error_of([] { pd::export_format_of_path("a/b.fbx"); }), "b.fbx"));
}

TEST(ExportGltf, StrongestFourWeightsAreRenormalised) {
  std::vector<float> w(24, 0.0f);
  w[3] = 0.5f, w[7] = 0.2f, w[1] = 0.1f, w[20] = 0.1f, w[9] = 0.1f;
  std::vector<uint8_t> j4;
  std::vector<float> w4;
  pd::strongest_four_weights(w, j4, w4);
  EXPECT_EQ(j4[0], 3);
  EXPECT_EQ(j4[1], 7);
  EXPECT_NEAR(w4[0], 0.5f / 0.9f, 1e-6f);
  EXPECT_NEAR(w4[1], 0.2f / 0.9f, 1e-6f);
  EXPECT_EQ(w4[0] + w4[1] + w4[2] + w4[3], 1.0f);
  // Fewer than 4 non-zero weights: the empty slots name joint 0 with weight 0.
  std::vector<float> two(24, 0.0f);
  two[5] = 0.75f, two[6] = 0.25f;
  pd::strongest_four_weights(two, j4, w4);
  EXPECT_EQ(std::vector<uint8_t>(j4.begin(), j4.end()), std::vector<uint8_t>({5, 6, 0, 0}));
  EXPECT_EQ(std::vector<float>(w4.begin(), w4.end()), std::vector<float>({0.75f, 0.25f, 0.0f, 0.0f}));
}
