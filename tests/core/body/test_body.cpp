#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "core/body/body.h"
#include "core/body/body_model.h"
#include "core/body/make_body.h"
#include "core/body/marching_cubes.h"
#include "core/geom/rotation.h"
#include "core/io/npy_tensor.h"
#include "core/io/npz.h"
#include "core/util/error.h"
#include "core/util/files.h"

namespace fs = std::filesystem;

namespace {

const pd::BodyModel& default_model() {
  static pd::BodyModel m = pd::load_body_model(pd::default_body_path());
  return m;
}

// A coarse generated body: fast enough for tests that need a fresh file.
pd::MakeBodyOptions small_options(uint64_t seed) {
  pd::MakeBodyOptions o;
  o.seed = seed;
  o.voxel = 0.03;
  o.shape_samples = 14;
  o.num_betas = 4;
  o.relax_iterations = 3;
  o.weight_smoothing = 8;
  return o;
}

const pd::BodyModel& small_model() {
  static pd::BodyModel m = pd::make_default_body(small_options(3));
  return m;
}

fs::path temp_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("pd_test_body_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

torch::Tensor rest_joints(const pd::BodyModel& m) { return torch::matmul(m.J_regressor, m.v_template); }

std::string expect_load_error(const std::string& path) {
  try {
    pd::load_body_model(path);
  } catch (const pd::Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected pd::Error loading " << path;
  return {};
}

}  // namespace

TEST(Lbs, RestPoseReproducesTemplate) {
  const pd::BodyModel& m = default_model();
  torch::Tensor betas = torch::zeros({2, m.num_betas()});
  torch::Tensor pose = torch::zeros({2, 72});
  torch::Tensor trans = torch::zeros({2, 3});
  trans[1] = torch::tensor({0.5f, -1.0f, 2.0f});
  pd::LbsOutput o = pd::lbs(m, betas, pose, trans);
  EXPECT_TRUE(torch::allclose(o.vertices[0], m.v_template, 0, 1e-5));
  EXPECT_TRUE(torch::allclose(o.vertices[1], m.v_template + trans[1], 0, 1e-5));
  EXPECT_TRUE(torch::allclose(o.joints[0], rest_joints(m), 0, 1e-5));
  // Rest transforms are identities (plus the translation).
  EXPECT_TRUE(torch::allclose(o.transforms[0], torch::eye(4).expand({24, 4, 4}), 0, 1e-5));
}

TEST(Lbs, ElbowRotationMovesWristAsGeometrySays) {
  const pd::BodyModel& m = default_model();
  torch::Tensor pose = torch::zeros({1, 24, 3});
  pose[0][18][1] = -M_PI / 2;  // left elbow, -90 deg about +Y: the forearm (+X) turns to +Z
  pd::LbsOutput o = pd::lbs(m, torch::Tensor(), pose, torch::Tensor());
  torch::Tensor J = rest_joints(m);
  torch::Tensor elbow = J[18], wrist = J[20], hand = J[22];
  torch::Tensor d = wrist - elbow;
  // R_y(-90): (x, y, z) -> (-z, y, x)
  torch::Tensor expect_wrist = elbow + torch::stack({-d[2], d[1], d[0]});
  torch::Tensor dh = hand - elbow;
  torch::Tensor expect_hand = elbow + torch::stack({-dh[2], dh[1], dh[0]});
  EXPECT_TRUE(torch::allclose(o.joints[0][20], expect_wrist, 0, 1e-5)) << o.joints[0][20] << expect_wrist;
  EXPECT_TRUE(torch::allclose(o.joints[0][22], expect_hand, 0, 1e-5));
  EXPECT_GT((o.joints[0][20][2] - elbow[2]).item<float>(), 0.15f);  // the forearm points forward now
  for (int j = 0; j < 24; ++j) {
    if (j == 20 || j == 22) continue;
    EXPECT_TRUE(torch::allclose(o.joints[0][j], J[j], 0, 1e-5)) << "joint " << j << " should not move";
  }
  // Vertices skinned only to the wrist/hand move rigidly with them.
  torch::Tensor w = m.weights.index({torch::indexing::Slice(), torch::tensor({20, 22})}).sum(1);
  torch::Tensor rigid = (w > 0.9999).nonzero().flatten();
  ASSERT_GT(rigid.numel(), 10);
  torch::Tensor v0 = m.v_template.index_select(0, rigid) - elbow;
  torch::Tensor expect = elbow + torch::stack({-v0.select(1, 2), v0.select(1, 1), v0.select(1, 0)}, 1);
  EXPECT_TRUE(torch::allclose(o.vertices[0].index_select(0, rigid), expect, 0, 1e-4));
}

TEST(Lbs, AutogradMatchesFiniteDifferences) {
  const pd::BodyModel& f = small_model();
  pd::BodyModel m = f;
  auto opt = torch::TensorOptions().dtype(torch::kFloat64);
  torch::manual_seed(0);
  torch::Tensor pose = (0.4 * torch::randn({1, 72}, opt)).requires_grad_();
  pose.data()[0].narrow(0, 60, 3).zero_();  // one joint exactly at zero (series branch)
  torch::Tensor betas = torch::randn({1, m.num_betas()}, opt).requires_grad_();
  torch::Tensor trans = torch::randn({1, 3}, opt).requires_grad_();
  torch::Tensor wv = torch::randn({1, m.num_vertices(), 3}, opt);
  torch::Tensor wj = torch::randn({1, 24, 3}, opt);
  auto loss_of = [&](const torch::Tensor& p, const torch::Tensor& b, const torch::Tensor& t) {
    pd::LbsOutput o = pd::lbs(m, b, p, t);
    return (o.vertices * wv).sum() + (o.joints * wj).sum();
  };
  torch::Tensor loss = loss_of(pose, betas, trans);
  loss.backward();
  torch::NoGradGuard ng;
  const double eps = 1e-6;
  auto check = [&](torch::Tensor param, const torch::Tensor& grad, const char* name) {
    for (int64_t i = 0; i < param.size(1); ++i) {
      torch::Tensor p = param.detach().clone(), q = param.detach().clone();
      p[0][i] += eps;
      q[0][i] -= eps;
      double lp, lq;
      if (name[0] == 'p') {
        lp = loss_of(p, betas, trans).item<double>();
        lq = loss_of(q, betas, trans).item<double>();
      } else if (name[0] == 'b') {
        lp = loss_of(pose, p, trans).item<double>();
        lq = loss_of(pose, q, trans).item<double>();
      } else {
        lp = loss_of(pose, betas, p).item<double>();
        lq = loss_of(pose, betas, q).item<double>();
      }
      double fd = (lp - lq) / (2 * eps);
      double ad = grad[0][i].item<double>();
      EXPECT_NEAR(ad, fd, 1e-5 * std::max(1.0, std::fabs(fd))) << name << "[" << i << "]";
    }
  };
  check(pose, pose.grad(), "pose");
  check(betas, betas.grad(), "betas");
  check(trans, trans.grad(), "trans");
}

TEST(Lbs, AxisAngleIsARotation) {
  torch::Tensor aa = torch::tensor({{0.0, 0.0, M_PI / 2}, {1e-9, 0.0, 0.0}, {0.3, -1.2, 2.0}}, torch::kFloat64);
  torch::Tensor R = pd::axis_angle_to_matrix(aa);
  ASSERT_EQ(R.sizes(), (std::vector<int64_t>{3, 3, 3}));
  // About +Z by 90 deg: +X -> +Y.
  torch::Tensor x = torch::tensor({1.0, 0.0, 0.0}, torch::kFloat64);
  EXPECT_TRUE(torch::allclose(torch::matmul(R[0], x), torch::tensor({0.0, 1.0, 0.0}, torch::kFloat64), 0, 1e-12));
  EXPECT_TRUE(torch::allclose(R[1], torch::eye(3, torch::kFloat64), 0, 1e-8));
  EXPECT_TRUE(torch::allclose(torch::matmul(R[2], R[2].t()), torch::eye(3, torch::kFloat64), 0, 1e-12));
  EXPECT_NEAR(torch::det(R[2]).item<double>(), 1.0, 1e-12);
  // The axis is fixed by the rotation.
  EXPECT_TRUE(torch::allclose(torch::matmul(R[2], aa[2]), aa[2], 0, 1e-12));
}

TEST(Lbs, ScalarAxisAngleAgreesWithTorch) {
  // The torch-free Rodrigues (core/geom/rotation.h) and the torch one are the same
  // formula: random vectors, tiny angles around the series switch (t^2 = 1e-6) and zero.
  torch::manual_seed(7);
  torch::Tensor aa = torch::cat({torch::randn({64, 3}, torch::kFloat64) * 2.0,
                                 torch::randn({32, 3}, torch::kFloat64) * 1e-3,
                                 torch::randn({16, 3}, torch::kFloat64) * 1e-6,
                                 torch::tensor({{0.0, 0.0, 0.0}, {1e-3, 0.0, 0.0}, {0.0, 0.0, M_PI}}, torch::kFloat64)});
  torch::Tensor R = pd::axis_angle_to_matrix(aa).contiguous();
  for (int64_t i = 0; i < aa.size(0); ++i) {
    const double* a = aa[i].contiguous().data_ptr<double>();
    const std::array<double, 9> r = pd::axis_angle_to_matrix(a);
    const std::array<double, 9> rf = pd::axis_angle_to_matrix(std::array<float, 3>{float(a[0]), float(a[1]), float(a[2])}.data());
    const torch::Tensor Rf = pd::axis_angle_to_matrix(aa[i].to(torch::kFloat32)).to(torch::kFloat64).contiguous();
    for (int k = 0; k < 9; ++k) {
      EXPECT_NEAR(r[k], R[i].view({9})[k].item<double>(), 1e-12) << "vector " << i << " entry " << k;
      EXPECT_NEAR(rf[k], Rf.view({9})[k].item<double>(), 1e-6) << "float vector " << i << " entry " << k;
    }
  }
}

TEST(Body, FastPathMatchesTorchLbs) {
  pd::Body body(pd::default_body_path());
  const pd::BodyModel& m = body.model();
  pd::BodyParams p;
  torch::manual_seed(1);
  torch::Tensor pose = 0.5 * torch::randn({72});
  torch::Tensor betas = torch::randn({10});
  for (int i = 0; i < 72; ++i) p.pose[i] = pose[i].item<float>();
  for (int i = 0; i < 10; ++i) p.betas[i] = betas[i].item<float>();
  p.trans = {0.1f, 0.2f, -0.3f};
  pd::PosedBody fast = body.pose(p);
  pd::LbsOutput o = pd::lbs(m, betas.narrow(0, 0, std::min(10, m.num_betas())).unsqueeze(0), pose.unsqueeze(0),
                            torch::tensor({0.1f, 0.2f, -0.3f}).unsqueeze(0));
  torch::Tensor fv = torch::from_blob(fast.vertices.data(), {m.num_vertices(), 3}, torch::kFloat32);
  torch::Tensor fj = torch::from_blob(fast.joints.data(), {24, 3}, torch::kFloat32);
  EXPECT_TRUE(torch::allclose(fv, o.vertices[0], 0, 1e-4));
  EXPECT_TRUE(torch::allclose(fj, o.joints[0], 0, 1e-4));
  // Normals: unit length and, on the rest body, pointing away from the centre of the torso.
  pd::PosedBody rest = body.pose(pd::BodyParams{});
  ASSERT_EQ(rest.normals.size(), rest.vertices.size());
  int outward = 0, torso = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    const float* n = &rest.normals[3 * v];
    EXPECT_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0f, 1e-4f);
    if (body.parts()[v] != 0) continue;
    ++torso;
    const float* x = &rest.vertices[3 * v];
    outward += (n[0] * x[0] + n[2] * x[2]) > 0;
  }
  EXPECT_GT(outward, 0.9 * torso);
  // Drape points: 8192 of them, identical to the torch path.
  std::vector<float> dp = body.drape_points(fast);
  ASSERT_EQ(dp.size(), 8192u * 3);
  torch::Tensor tp = pd::drape_points(m, o.vertices);
  EXPECT_TRUE(torch::allclose(torch::from_blob(dp.data(), {1, 8192, 3}, torch::kFloat32), tp, 0, 1e-4));
}

TEST(Body, DefaultBodyFollowsSmplConventions) {
  const pd::BodyModel& m = default_model();
  torch::Tensor J = rest_joints(m);
  auto x = [&](int j) { return J[j][0].item<float>(); };
  auto y = [&](int j) { return J[j][1].item<float>(); };
  EXPECT_GT(x(1), 0.03f);   // left hip on +X
  EXPECT_LT(x(2), -0.03f);
  EXPECT_GT(x(16), 0.1f);   // left shoulder on +X
  EXPECT_GT(y(15), y(0) + 0.4f);  // head above the pelvis
  EXPECT_LT(y(7), y(0) - 0.7f);   // ankles well below
  EXPECT_NEAR(J[0].norm().item<float>(), 0.0f, 0.05f);  // pelvis near the origin
  // T-pose: arms along +-X at shoulder height.
  for (int j : {18, 20, 22}) {
    EXPECT_GT(x(j), x(16) + 0.2f * (j == 18 ? 1 : 2));
    EXPECT_NEAR(y(j), y(16), 0.03f);
    EXPECT_LT(x(j + 1), -x(16));
  }
  // Nose in front (+Z) of the head joint.
  ASSERT_TRUE(m.landmarks.count("nose"));
  EXPECT_GT(m.v_template[m.landmarks.at("nose")][2].item<float>(), J[15][2].item<float>() + 0.05f);
  for (int i = 0; i < pd::kNumLandmarkNames; ++i) EXPECT_TRUE(m.landmarks.count(pd::kLandmarkNames[i])) << pd::kLandmarkNames[i];
  // Left landmarks on the left.
  EXPECT_GT(m.v_template[m.landmarks.at("left_eye")][0].item<float>(), 0.0f);
  EXPECT_LT(m.v_template[m.landmarks.at("right_heel")][0].item<float>(), 0.0f);
  EXPECT_LT(m.v_template[m.landmarks.at("left_heel")][2].item<float>(),
            m.v_template[m.landmarks.at("left_big_toe")][2].item<float>() - 0.15f);
}

TEST(Body, PresetsPoseTheBodyAsNamed) {
  std::vector<std::string> names = pd::pose_preset_names();
  EXPECT_GE(names.size(), 6u);
  for (const char* n : {"t-pose", "a-pose", "walk", "sit", "arms-raised"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  EXPECT_THROW(pd::pose_preset("no-such-pose"), pd::Error);
  pd::Body body(pd::default_body_path());
  pd::PosedBody t = body.pose(pd::pose_preset("t-pose"));
  pd::PosedBody a = body.pose(pd::pose_preset("a-pose"));
  for (int wrist : {20, 21}) {
    EXPECT_LT(a.joints[3 * wrist + 1], t.joints[3 * wrist + 1] - 0.2f) << "a-pose lowers the hands";
    EXPECT_GT(std::fabs(a.joints[3 * wrist]), 0.3f);
  }
  pd::PosedBody up = body.pose(pd::pose_preset("arms-raised"));
  EXPECT_GT(up.joints[3 * 20 + 1], t.joints[3 * 20 + 1] + 0.2f);
  pd::PosedBody sit = body.pose(pd::pose_preset("sit"));
  EXPECT_GT(sit.joints[3 * 4 + 2], 0.3f);  // knees forward
  EXPECT_NEAR(sit.joints[3 * 4 + 1], sit.joints[3 * 1 + 1], 0.08f);  // thighs horizontal
  pd::PosedBody walk = body.pose(pd::pose_preset("walk"));
  EXPECT_GT(walk.joints[3 * 7 + 2], walk.joints[3 * 8 + 2] + 0.2f);  // left foot ahead
}

TEST(Generator, SameSeedGivesIdenticalBytes) {
  fs::path d = temp_dir("determinism");
  pd::save_body_model(small_model(), (d / "a.npz").string());
  pd::save_body_model(pd::make_default_body(small_options(3)), (d / "b.npz").string());
  pd::save_body_model(pd::make_default_body(small_options(4)), (d / "c.npz").string());
  std::string a = pd::read_file((d / "a.npz").string());
  EXPECT_EQ(a, pd::read_file((d / "b.npz").string()));
  EXPECT_NE(a, pd::read_file((d / "c.npz").string()));
  fs::remove_all(d);
}

TEST(Generator, SmallBodyIsAValidSmplShapedModel) {
  const pd::BodyModel& m = small_model();
  std::vector<std::array<int, 3>> faces;
  torch::Tensor f = m.faces.contiguous();
  for (int64_t i = 0; i < f.size(0); ++i)
    faces.push_back({(int)f[i][0].item<int64_t>(), (int)f[i][1].item<int64_t>(), (int)f[i][2].item<int64_t>()});
  EXPECT_TRUE(pd::is_watertight(faces, m.num_vertices()));
  EXPECT_TRUE(torch::allclose(m.weights.sum(1), torch::ones({m.num_vertices()}), 0, 1e-5));
  EXPECT_TRUE(torch::allclose(m.J_regressor.sum(1), torch::ones({24}), 0, 1e-4));
  EXPECT_EQ(m.num_betas(), 4);
  EXPECT_EQ(m.drape_indices.size(0), 8192);
  // Betas have unit variance over the generated shapes: one unit moves the
  // surface by a visible amount (mm to cm), and the components are orthogonal.
  torch::Tensor sd = m.shapedirs.reshape({-1, m.num_betas()});
  torch::Tensor gram = torch::matmul(sd.t(), sd);
  torch::Tensor off = gram - torch::diag(torch::diag(gram));
  EXPECT_LT(off.abs().max().item<float>(), 1e-3f * gram.diag().max().item<float>());
  float rms0 = std::sqrt(gram[0][0].item<float>() / m.num_vertices());
  EXPECT_GT(rms0, 0.005f);
  EXPECT_LT(rms0, 0.2f);
  // Drape input excludes head, hands and feet.
  torch::Tensor used = m.drape_pairs.flatten();
  torch::Tensor up = m.parts.index_select(0, used);
  for (pd::BodyPart p : {pd::BodyPart::Head, pd::BodyPart::LeftHand, pd::BodyPart::RightFoot})
    EXPECT_EQ((up == static_cast<int64_t>(p)).sum().item<int64_t>(), 0);
}

TEST(Loader, BadFilesAreErrorsNamingTheKey) {
  fs::path d = temp_dir("loader");
  std::string good = (d / "good.npz").string();
  pd::save_body_model(small_model(), good);
  pd::NpzArchive base = pd::read_npz(good);
  const int64_t V = small_model().num_vertices();
  auto write_variant = [&](const std::string& name, const std::function<void(pd::NpzArchive&)>& edit) {
    pd::NpzArchive a = base;
    edit(a);
    std::string p = (d / name).string();
    pd::write_npz(p, a);
    return p;
  };
  // Missing key.
  std::string msg = expect_load_error(write_variant("missing.npz", [](pd::NpzArchive& a) { a.erase("weights"); }));
  EXPECT_NE(msg.find("'weights'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing"), std::string::npos) << msg;
  // Wrong dtype.
  msg = expect_load_error(write_variant("dtype.npz", [&](pd::NpzArchive& a) {
    std::vector<int32_t> z(static_cast<size_t>(24 * V), 0);
    a["J_regressor"] = pd::NpyArray::from_int32(z, {24, V});
  }));
  EXPECT_NE(msg.find("'J_regressor'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("float"), std::string::npos) << msg;
  msg = expect_load_error(write_variant("fdtype.npz", [&](pd::NpzArchive& a) {
    a["f"] = pd::NpyArray::from_floats(a["f"].to_floats(), a["f"].shape);
  }));
  EXPECT_NE(msg.find("'f'"), std::string::npos) << msg;
  // Wrong shape.
  msg = expect_load_error(write_variant("shape.npz", [&](pd::NpzArchive& a) {
    a["weights"] = pd::NpyArray::from_floats(std::vector<float>(static_cast<size_t>(V * 23), 1.0f / 23), {V, 23});
  }));
  EXPECT_NE(msg.find("'weights'"), std::string::npos) << msg;
  EXPECT_NE(msg.find(", 24)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("(" + std::to_string(V) + ", 23)"), std::string::npos) << msg;
  msg = expect_load_error(write_variant("faces_range.npz", [&](pd::NpzArchive& a) {
    std::vector<int64_t> f = a["f"].to_ints();
    f[5] = V + 3;
    a["f"] = pd::NpyArray::from_ints(f, a["f"].shape);
  }));
  EXPECT_NE(msg.find("'f'"), std::string::npos) << msg;
  // Truncated file.
  std::string bytes = pd::read_file(good);
  std::string cut = (d / "cut.npz").string();
  pd::write_file_atomic(cut, bytes.substr(0, bytes.size() * 2 / 3));
  msg = expect_load_error(cut);
  EXPECT_NE(msg.find("cut.npz"), std::string::npos) << msg;
  // float64 arrays, uint32 faces and a SMPL-style kintree (root parent 2^32-1) are accepted.
  std::string smpl_like = write_variant("smpl_like.npz", [&](pd::NpzArchive& a) {
    std::vector<float> vf = a["v_template"].to_floats();
    a["v_template"] = pd::NpyArray::from_doubles(std::vector<double>(vf.begin(), vf.end()), {V, 3});
    std::vector<int64_t> f = a["f"].to_ints();
    pd::NpyArray fu;
    fu.dtype = "<u4";
    fu.shape = a["f"].shape;
    for (int64_t x : f) {
      uint32_t u = static_cast<uint32_t>(x);
      fu.data.append(reinterpret_cast<const char*>(&u), 4);
    }
    a["f"] = fu;
    std::vector<int64_t> kt = a["kintree_table"].to_ints();
    kt[0] = 4294967295LL;
    a["kintree_table"] = pd::NpyArray::from_ints(kt, {2, 24});
    a.erase("parts");
    a.erase("drape_pairs");
    a.erase("drape_indices");
  });
  pd::BodyModel m = pd::load_body_model(smpl_like);
  EXPECT_TRUE(torch::equal(m.v_template, small_model().v_template));
  EXPECT_EQ(m.parents[0], -1);
  EXPECT_EQ(m.parents[15], 12);
  // Parts from the dominant weight, drape input computed.
  EXPECT_EQ(m.parts.size(0), V);
  EXPECT_GT((m.parts == static_cast<int64_t>(pd::BodyPart::Head)).sum().item<int64_t>(), 10);
  EXPECT_EQ(m.drape_indices.size(0), 8192);
  fs::remove_all(d);
}

TEST(BodyInfo, JsonDescribesTheDefaultBody) {
  fs::path d = temp_dir("info");
  std::string out = (d / "out.json").string();
  std::string cmd = std::string(PD_TEST_BINARY) + " body-info --json > " + out + " 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  nlohmann::json j = nlohmann::json::parse(pd::read_file(out));
  const pd::BodyModel& m = default_model();
  EXPECT_EQ(j["vertices"].get<int>(), m.num_vertices());
  EXPECT_EQ(j["faces"].get<int64_t>(), m.faces.size(0));
  EXPECT_EQ(j["joints"].get<int>(), 24);
  EXPECT_EQ(j["betas"].get<int>(), 10);
  EXPECT_EQ(j["drape_points"].get<int>(), 8192);
  EXPECT_TRUE(j["watertight"].get<bool>());
  EXPECT_NEAR(j["height_m"].get<double>(), 1.70, 0.06);
  EXPECT_GE(m.num_vertices(), 7000);
  EXPECT_LE(m.num_vertices(), 15000);
  // A broken file: non-zero exit, no JSON on stdout.
  std::string broken = (d / "broken.npz").string();
  pd::write_file_atomic(broken, "not a zip");
  cmd = std::string(PD_TEST_BINARY) + " body-info --json --body " + broken + " > " + out + " 2>/dev/null";
  EXPECT_NE(std::system(cmd.c_str()), 0);
  EXPECT_TRUE(pd::read_file(out).empty());
  fs::remove_all(d);
}

TEST(PoseFile, ReadsPoseTransAndBetasAndNamesBadFields) {
  fs::path d = temp_dir("pose_file");
  auto write = [&](const std::string& name, const std::string& text) {
    std::string p = (d / name).string();
    pd::write_file_atomic(p, text);
    return p;
  };
  nlohmann::json j;
  std::vector<double> pose(72, 0.0);
  pose[3 * 18 + 1] = -0.4;  // left elbow
  j["pose"] = pose;
  j["trans"] = {0.1, 0.2, 0.3};
  j["betas"] = {1.5, -0.5};
  pd::BodyParams p = pd::load_pose_file(write("ok.json", j.dump()));
  EXPECT_FLOAT_EQ(p.pose[3 * 18 + 1], -0.4f);
  EXPECT_FLOAT_EQ(p.trans[2], 0.3f);
  EXPECT_FLOAT_EQ(p.betas[0], 1.5f);
  EXPECT_FLOAT_EQ(p.betas[1], -0.5f);
  EXPECT_FLOAT_EQ(p.betas[2], 0.0f);
  auto message = [&](const std::string& text) {
    std::string path = write("bad.json", text);
    try {
      pd::load_pose_file(path);
    } catch (const pd::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("{\"pose\": [1, 2]}").find("pose"), std::string::npos);
  EXPECT_NE(message("{\"trans\": [0, 0, 0]}").find("\"pose\""), std::string::npos);
  EXPECT_NE(message("not json").find("invalid JSON"), std::string::npos);
  j["betas"] = std::vector<double>(11, 0.0);
  EXPECT_NE(message(j.dump()).find("betas"), std::string::npos);
  fs::remove_all(d);
}
