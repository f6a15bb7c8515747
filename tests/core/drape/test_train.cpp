// GLO trainer, model files and the torch-free Draper facade.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "core/body/body.h"
#include "core/drape/drape.h"
#include "core/drape/losses.h"
#include "core/drape/model_file.h"
#include "core/drape/code_fit.h"
#include "core/drape/train.h"
#include "core/drape/warm_start.h"
#include "core/garment/dataset_io.h"
#include "core/garment/garment_mesh.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "tests/core/drape/drape_test_data.h"
#include "tests/temp_dir.h"

namespace {

namespace fs = std::filesystem;

TEST(DrapeTrain, TinyModelOverfitsTinyDataset) {
  pd::DrapeData data = tiny_data(2, 2, 256, 1);
  pd::DrapeModel model = pd::make_drape_model(tiny_config(), 2, 0.1, 7);
  pd::DrapeTrainOptions opt = tiny_train_options(150, 4, 256);
  opt.seed = 3;
  pd::DrapeTrainLog log = pd::train_drape(model, data, nullptr, opt);
  ASSERT_EQ(log.train_loss.size(), 150u);
  const double first = log.train_loss.front(), last = log.train_loss.back();
  EXPECT_LT(last, first / 10) << "first " << first << " last " << last;
  // The learned codes separate the outfits.
  EXPECT_GT((model.codes[0] - model.codes[1]).norm().item<float>(), 1e-3);
  EXPECT_LE(model.codes.norm(2, 1).max().item<float>(), 1.0f + 1e-5);
}

TEST(DrapeTrain, SameSeedSameModel) {
  pd::DrapeData data = tiny_data(2, 1, 128, 2);
  pd::DrapeTrainOptions opt;
  opt.epochs = 3;
  opt.batch = 2;
  opt.points = 64;
  opt.seed = 5;
  pd::DrapeModel a = pd::make_drape_model(tiny_config(), 2, 0.1, 1);
  pd::DrapeModel b = pd::make_drape_model(tiny_config(), 2, 0.1, 1);
  pd::train_drape(a, data, nullptr, opt);
  pd::train_drape(b, data, nullptr, opt);
  EXPECT_TRUE(torch::equal(a.codes, b.codes));
  auto pa = a.net->parameters(), pb = b.net->parameters();
  for (size_t i = 0; i < pa.size(); ++i) EXPECT_TRUE(torch::equal(pa[i], pb[i]));
}

TEST(DrapeTrain, ModelFileRoundTripAndBodyCheck) {
  const fs::path dir = fs::temp_directory_path() / ("pd_drape_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string body_a = (dir / "a.npz").string(), body_b = (dir / "b.npz").string();
  pd::write_file_atomic(body_a, "body A bytes");
  pd::write_file_atomic(body_b, pd::read_file(pd::default_body_path()));  // a real body (garbage is "not a body")
  pd::DrapeModel m = pd::make_drape_model(tiny_config(), 3, 0.1, 11);
  m.outfit_ids = {"x", "y", "z"};
  m.outfit_classes = {"skirt", "dress", "top"};
  m.body_fingerprint = pd::body_fingerprint(body_a);
  m.body_name = "a.npz";
  const std::string path = (dir / "m.pt").string();
  pd::save_drape_model(m, path);
  pd::DrapeModel l = pd::load_drape_model(path, body_a);
  EXPECT_EQ(l.outfit_classes, m.outfit_classes);
  EXPECT_TRUE(torch::equal(l.codes, m.codes));
  torch::NoGradGuard ng;
  torch::Tensor p = torch::rand({1, 500, 3}), z = torch::randn({1, 8});
  m.net->eval();
  EXPECT_TRUE(torch::allclose(m.net->forward(p, z), l.net->forward(p, z)));
  // Another body: a clear error naming the model's body.
  try {
    pd::load_drape_model(path, body_b);
    ADD_FAILURE() << "expected an error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("another body"), std::string::npos) << e.what();
  }
  pd::write_file_atomic((dir / "bad.pt").string(), "not a model");
  EXPECT_THROW(pd::load_drape_model((dir / "bad.pt").string()), std::exception);
  EXPECT_THROW(pd::load_drape_model((dir / "missing.pt").string()), std::exception);

  // The torch-free facade gives the same points as the torch path.
  pd::Draper dr;
  EXPECT_THROW(dr.drape(std::vector<float>(8), std::vector<float>(30), {0, 0, 0}), std::exception);
  dr.load(path, body_a);
  EXPECT_EQ(dr.num_training_codes(), 3);
  EXPECT_EQ(dr.training_class(1), "dress");
  std::vector<float> code = dr.training_code(2);
  std::vector<float> body(p.data_ptr<float>(), p.data_ptr<float>() + p.numel());
  std::vector<float> out = dr.drape(code, body, {0.1f, 0.2f, 0.3f});
  torch::Tensor ref = pd::drape_world(l.net, p, torch::tensor({{0.1f, 0.2f, 0.3f}}), l.codes.narrow(0, 2, 1));
  ASSERT_EQ(out.size(), static_cast<size_t>(ref.numel()));
  EXPECT_LT((torch::from_blob(out.data(), ref.sizes()) - ref).abs().max().item<float>(), 1e-5);
  EXPECT_EQ(dr.random_code(4).size(), 8u);
  EXPECT_THROW(dr.drape(std::vector<float>(7), body, {0, 0, 0}), std::exception);
  fs::remove_all(dir);
}

TEST(DrapeTrain, CheckpointResumeContinuesTraining) {
  const fs::path dir = fs::temp_directory_path() / ("pd_drape_ck_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  pd::DrapeData data = tiny_data(2, 1, 128, 4);
  pd::DrapeTrainOptions opt;
  opt.batch = 2;
  opt.points = 64;
  opt.checkpoint = (dir / "ck.pt").string();
  opt.epochs = 2;
  pd::DrapeModel a = pd::make_drape_model(tiny_config(), 2, 0.1, 1);
  pd::train_drape(a, data, nullptr, opt);
  ASSERT_TRUE(fs::exists(opt.checkpoint));
  opt.epochs = 4;
  opt.resume = true;
  pd::DrapeModel b = pd::make_drape_model(tiny_config(), 2, 0.1, 99);
  pd::DrapeTrainLog log = pd::train_drape(b, data, nullptr, opt);
  EXPECT_EQ(log.train_loss.size(), 4u);  // 2 from the checkpoint + 2 new
  fs::remove_all(dir);
}

}  // namespace

// A time limit inside an epoch keeps the steps taken but counts only complete epochs, so
// --resume runs the interrupted epoch again in full.
TEST(DrapeTrain, TimeLimitInsideAnEpochIsRepeatedOnResume) {
  const fs::path dir = fs::temp_directory_path() / ("pd_drape_tl_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  pd::DrapeData data = tiny_data(2, 2, 128, 4);
  ASSERT_GE(data.num_samples(), 2);
  pd::DrapeTrainOptions opt;
  opt.batch = 1;  // several steps per epoch
  opt.points = 64;
  opt.checkpoint = (dir / "ck.pt").string();
  opt.epochs = 2;
  opt.max_minutes = 1e-9;  // out of time after the first step
  pd::DrapeModel a = pd::make_drape_model(tiny_config(), 2, 0.1, 1);
  const torch::Tensor before = a.net->parameters()[0].detach().clone();
  pd::DrapeTrainLog first = pd::train_drape(a, data, nullptr, opt);
  EXPECT_EQ(first.train_loss.size(), 0u);
  EXPECT_EQ(first.steps, 1);
  const pd::DrapeModel ck = pd::load_drape_model(opt.checkpoint);
  EXPECT_EQ(nlohmann::json::parse(ck.training_json)["epochs_done"].get<int>(), 0);
  EXPECT_FALSE(torch::equal(ck.net->parameters()[0], before));  // the step taken is kept
  opt.max_minutes = 0;
  opt.resume = true;
  pd::DrapeModel b = pd::make_drape_model(tiny_config(), 2, 0.1, 99);
  pd::DrapeTrainLog log = pd::train_drape(b, data, nullptr, opt);
  EXPECT_EQ(log.train_loss.size(), 2u);
  EXPECT_EQ(log.steps, 1 + 2 * data.num_samples());
  fs::remove_all(dir);
}

// --init: the network and the codes of outfits with the same id come from the other model; new
// outfits keep their fresh codes; another network config is a clear error.
TEST(DrapeTrain, InitFromModelCopiesTheNetworkAndMatchingCodes) {
  pd::DrapeModel src = pd::make_drape_model(tiny_config(), 2, 0.1, 1);
  src.outfit_ids = {"00000", "00001"};
  pd::DrapeModel dst = pd::make_drape_model(tiny_config(), 3, 0.1, 2);
  dst.outfit_ids = {"00001", "00002", "00000"};
  src.outfit_classes = {"skirt", "dress"};
  dst.outfit_classes = {"dress", "top", "skirt"};
  const torch::Tensor fresh = dst.codes[1].clone();
  ASSERT_FALSE(torch::equal(dst.codes[0], src.codes[1]));
  EXPECT_EQ(pd::init_from_model(dst, src, "--init a.pt").copied, 2);
  EXPECT_TRUE(torch::equal(dst.codes[0], src.codes[1]));
  EXPECT_TRUE(torch::equal(dst.codes[2], src.codes[0]));
  EXPECT_TRUE(torch::equal(dst.codes[1], fresh));
  auto ps = src.net->parameters(), pd_ = dst.net->parameters();
  ASSERT_EQ(ps.size(), pd_.size());
  for (size_t i = 0; i < ps.size(); ++i) EXPECT_TRUE(torch::equal(ps[i], pd_[i]));
  // Same output: the copied network with the copied code drapes the same.
  torch::NoGradGuard ng;
  src.net->eval();
  dst.net->eval();
  const torch::Tensor body = torch::rand({1, 64, 3}) - 0.5;
  EXPECT_TRUE(torch::allclose(src.net->forward(body, src.codes.narrow(0, 1, 1)),
                              dst.net->forward(body, dst.codes.narrow(0, 0, 1))));

  nlohmann::json wider = nlohmann::json::parse(tiny_config().json);
  wider["width"] = 48;
  pd::DrapeModel other = pd::make_drape_model(pd::parse_drape_config(wider.dump(), "wider"), 2, 0.1, 1);
  try {
    pd::init_from_model(dst, other, "--init wide.pt");
    FAIL() << "expected an error";
  } catch (const pd::Error& e) {
    EXPECT_NE(std::string(e.what()).find("--init wide.pt"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("width 48"), std::string::npos) << e.what();
  }
  nlohmann::json grid = nlohmann::json::parse(tiny_config().json);
  grid["block_types"]["A"][0]["grid"] = 32;  // same parameter shapes, another function
  pd::DrapeModel regrid = pd::make_drape_model(pd::parse_drape_config(grid.dump(), "grid"), 2, 0.1, 1);
  EXPECT_THROW(pd::init_from_model(dst, regrid, "--init grid.pt"), pd::Error);

  // A deeper config (the source's blocks and one more) grows from it; a shallower one does not.
  nlohmann::json deeper = nlohmann::json::parse(tiny_config().json);
  deeper["blocks"] = {"A", "A", "A"};
  pd::DrapeModel deep = pd::make_drape_model(pd::parse_drape_config(deeper.dump(), "deeper"), 3, 0.1, 3);
  deep.outfit_ids = dst.outfit_ids;
  deep.outfit_classes = dst.outfit_classes;
  const pd::InitFromModel g = pd::init_from_model(deep, src, "--init a.pt");
  EXPECT_EQ(g.grown_blocks, 1);
  EXPECT_EQ(g.copied, 2);
  EXPECT_TRUE(torch::equal(deep.codes[0], src.codes[1]));
  EXPECT_TRUE(torch::equal(deep.net->named_parameters()["b1_kv_w"], src.net->named_parameters()["b1_kv_w"]));
  EXPECT_THROW(pd::init_from_model(dst, deep, "--init deep.pt"), pd::Error);
}

// With the training data, a new outfit starts from the code of the source outfit of its class
// that drapes its first sample best, of any class when the source has none of its class
// (checked here against the Chamfer of each candidate code on that sample).
TEST(DrapeTrain, InitFromModelStartsNewOutfitsFromTheirBestFittingCode) {
  const pd::DrapeData data = tiny_data(3, 2, 256, 4);  // ids o0 o1 o2
  pd::DrapeModel src = pd::make_drape_model(tiny_config(), 4, 0.5, 3);
  src.outfit_ids = {"o0", "a", "b", "o1"};
  // src o0 and a have the class of data o0 and o2; src o1 is a dress (another outfit); no src outfit
  // has data o1's class.
  src.outfit_classes = {data.outfit_classes[0], data.outfit_classes[2], "dress", "dress"};
  ASSERT_EQ(data.outfit_classes[0], data.outfit_classes[2]);
  ASSERT_NE(data.outfit_classes[1], data.outfit_classes[0]);
  pd::DrapeModel dst = pd::make_drape_model(tiny_config(), 3, 0.1, 5);
  dst.outfit_ids = data.outfit_ids;
  dst.outfit_classes = data.outfit_classes;
  const pd::InitFromModel r = pd::init_from_model(dst, src, "--init a.pt", &data);
  EXPECT_EQ(r.copied, 1);
  EXPECT_EQ(r.nearest, 2);
  torch::NoGradGuard ng;
  dst.net->eval();
  for (int k = 1; k < 3; ++k) {
    const int64_t row = 2 * k;  // first sample of outfit k
    const torch::Tensor body = data.body_points[row].unsqueeze(0);
    const pd::CanonicalFrame frame = pd::canonical_frame(body, data.global_orient[row].unsqueeze(0));
    std::vector<double> loss;
    const int64_t n_candidates = k == 2 ? 2 : 4;  // o2: the two t-shirt codes; o1: all
    for (int64_t c = 0; c < n_candidates; ++c)
      loss.push_back(pd::chamfer_squared(frame.to_world(dst.net->forward(frame.to_canonical(body), src.codes.narrow(0, c, 1))),
                                         data.targets[row].unsqueeze(0)).item<double>());
    const int64_t best = std::min_element(loss.begin(), loss.end()) - loss.begin();
    EXPECT_TRUE(torch::allclose(dst.codes[k], pd::project_to_unit_ball(src.codes.narrow(0, best, 1)).squeeze(0)))
        << "outfit " << k << ": expected source code " << best;
  }
}

// A class the source has none of tries kInitAnyClassCandidates source codes, evenly spaced, not all
// of them: the new outfit's code is the best of exactly those.
TEST(DrapeTrain, InitFromModelTriesABoundedSetOfCodesForANewClass) {
  const pd::DrapeData data = tiny_data(1, 1, 128, 6);
  const int64_t n = 3 * pd::kInitAnyClassCandidates;
  pd::DrapeModel src = pd::make_drape_model(tiny_config(), n, 0.8, 11);
  src.outfit_ids.assign(static_cast<size_t>(n), "src");
  src.outfit_classes.assign(static_cast<size_t>(n), "dress");
  ASSERT_NE(data.outfit_classes[0], "dress");
  pd::DrapeModel dst = pd::make_drape_model(tiny_config(), 1, 0.1, 5);
  dst.outfit_ids = data.outfit_ids;
  dst.outfit_classes = data.outfit_classes;
  ASSERT_EQ(pd::init_from_model(dst, src, "--init a.pt", &data).nearest, 1);
  torch::NoGradGuard ng;
  dst.net->eval();
  const torch::Tensor body = data.body_points[0].unsqueeze(0);
  const pd::CanonicalFrame frame = pd::canonical_frame(body, data.global_orient[0].unsqueeze(0));
  const auto loss_of = [&](int64_t c) {
    return pd::chamfer_squared(frame.to_world(dst.net->forward(frame.to_canonical(body), src.codes.narrow(0, c, 1))),
                               data.targets[0].unsqueeze(0)).item<double>();
  };
  std::vector<double> loss;
  for (int64_t c = 0; c < n; ++c) loss.push_back(loss_of(c));
  int64_t best_tried = 0, best_all = 0;
  for (int64_t c = 0; c < n; ++c) {
    if (loss[c] < loss[best_all]) best_all = c;
    if (c % 3 == 0 && loss[c] < loss[best_tried]) best_tried = c;  // the rows k * n / 128
  }
  EXPECT_TRUE(torch::allclose(dst.codes[0], pd::project_to_unit_ball(src.codes.narrow(0, best_tried, 1)).squeeze(0)));
  // Had every code been tried, the best of all would have been taken (the test needs them to differ).
  EXPECT_NE(best_all % 3, 0) << "the seeds happen to put the best code among the tried ones";
}

namespace {
// tiny_data with its targets moved onto surfaces: each sample's body points projected radially onto
// a vertical cylinder around the body (radius 0.12 + 0.05 per outfit), a cloth-like sheet whose
// local planes are well defined.
pd::DrapeData tiny_surface_data() {
  pd::DrapeData d = tiny_data(2, 2, 256, 1);
  torch::Tensor t = d.body_points.clone();
  for (int64_t s = 0; s < t.size(0); ++s) {
    const float r = 0.12f + 0.05f * float(d.outfit[s].item<int64_t>());
    torch::Tensor xz = t[s].index_select(1, torch::tensor({0, 2}));
    const torch::Tensor rho = xz.norm(2, 1, true).clamp_min(1e-4);
    t[s].select(1, 0).copy_((r * xz.select(1, 0).unsqueeze(1) / rho).squeeze(1));
    t[s].select(1, 2).copy_((r * xz.select(1, 1).unsqueeze(1) / rho).squeeze(1));
  }
  d.targets = t;
  return d;
}

double mean_surface_distance(pd::DrapeModel& model, const pd::DrapeData& data) {
  pd::DrapeData d = data;
  pd::compute_target_normals(d);
  torch::NoGradGuard ng;
  model.net->eval();
  const torch::Tensor rows = torch::arange(d.num_samples(), torch::kInt64);
  const pd::DrapeBatch b = pd::make_drape_batch(d, rows, 0, false);
  const torch::Tensor pred = b.frame.to_world(model.net->forward(b.body_c, model.codes.index_select(0, d.outfit)));
  return pd::surface_squared(pred, b.target, b.target_normal).mean().item<double>();
}
}  // namespace

// The thin-surface term (train.surface_weight): the same training with it puts the predicted
// points closer to the targets' local planes; without it the run is the plain Chamfer one.
TEST(DrapeTrain, SurfaceTermPullsThePredictionOntoTheTargetSurface) {
  const pd::DrapeData data = tiny_surface_data();
  auto trained = [&](double surface_weight) {
    pd::DrapeModel model = pd::make_drape_model(tiny_config(), 2, 0.1, 7);
    pd::DrapeTrainOptions opt = tiny_train_options(40, 4, 128);
    opt.seed = 3;
    opt.surface_weight = surface_weight;
    const pd::DrapeTrainLog log = pd::train_drape(model, data, nullptr, opt);
    EXPECT_TRUE(std::isfinite(log.train_loss.back()));
    return mean_surface_distance(model, data);
  };
  const double plain = trained(0.0), with_term = trained(10.0);
  std::printf("mean squared distance across the target surface: %.3g m^2 plain, %.3g m^2 with the term\n", plain,
              with_term);
  EXPECT_LT(with_term, 0.8 * plain);
  // The option is read from a config and checked.
  EXPECT_EQ(pd::parse_train_options(R"({"train": {"surface_weight": 2.5}})", "t.json").surface_weight, 2.5);
  EXPECT_THROW(pd::parse_train_options(R"({"train": {"surface_weight": -1}})", "t.json"), pd::Error);
}
