// Degenerate and non-finite inputs of the draping network and its trainer, and the bench
// command's counts: errors naming the step or option, never a crash or a NaN model.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include "core/drape/model_file.h"
#include "core/drape/network.h"
#include "core/drape/ops.h"
#include "core/drape/train.h"
#include "core/util/error.h"
#include "core/util/error_text.h"
#include "core/util/files.h"
#include "tests/core/drape/drape_test_data.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

namespace {

using pd_test::has;
using pd_test::run_cli;
using pd_test::run_shell;

TEST(DrapeRobustness, ZeroPointsAreAnEmptyAdaInAndAClearNetworkError) {
  const torch::Tensor y = pd::drape_ops::adain(torch::zeros({1, 0, 16}), torch::zeros({1, 16}), torch::zeros({1, 16}), true);
  EXPECT_EQ(y.size(1), 0);
  pd::DrapeNet net(tiny_config());
  net->eval();
  torch::NoGradGuard ng;
  try {
    net->forward(torch::zeros({1, 0, 3}), torch::zeros({1, 8}));
    ADD_FAILURE() << "expected pd::Error";
  } catch (const pd::Error& e) {
    EXPECT_TRUE(has(e.what(), "N >= 1")) << e.what();
  }
}

TEST(DrapeRobustness, TrainingOnNaNDataStopsNamingTheStepAndWritesNoNaNModel) {
  const TempDir tmp("pd_train_nan");
  pd::DrapeData data = tiny_data(2, 2, 128, 1);
  data.targets[1][5][0] = NAN;
  pd::DrapeModel model = pd::make_drape_model(tiny_config(), 2, 0.1, 7);
  pd::DrapeTrainOptions opt;
  opt.epochs = 3;
  opt.batch = 4;
  opt.points = 128;
  opt.checkpoint = (tmp.dir / "m.pt.ckpt").string();
  try {
    pd::train_drape(model, data, nullptr, opt);
    ADD_FAILURE() << "expected pd::Error";
  } catch (const pd::Error& e) {
    EXPECT_TRUE(has(e.what(), "train-drape: the loss or its gradient is not finite") && has(e.what(), "epoch 1, step 1")) << e.what();
  }
  // The weights were not stepped with the NaN loss.
  for (const auto& p : model.net->parameters()) EXPECT_TRUE(torch::isfinite(p).all().item<bool>());
  EXPECT_FALSE(std::filesystem::exists(opt.checkpoint));
}

TEST(DrapeRobustness, BenchCountsMustBePositive) {
  int rc = 0;
  for (const char* args : {"--points 0", "--repeats 0"}) {  // --points -3, --paper-repeats 0: the same check
    const std::string out = run_cli(std::string("bench drape ") + args, &rc);
    EXPECT_EQ(rc, 1) << args << ": " << out;
    EXPECT_TRUE(has(out, std::string(args).substr(0, std::string(args).find(' ')) + ": expected a positive count"))
        << args << ": " << out;
  }
}

TEST(DrapeRobustness, TrainDrapesDefaultConfigResolvesOutsideTheRepository) {
  const TempDir tmp("pd_train_cwd");
  int rc = 0;
  // Run from an empty folder: the default config is found via the asset path, so the first
  // error is the missing data folder, not the config.
  const std::string out =
      run_shell("cd " + tmp.dir.string() + " && " + PD_TEST_BINARY + " train-drape --data missing_data --out m.pt", &rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_FALSE(has(out, "drape_fast.json")) << out;
  EXPECT_TRUE(has(out, "missing_data")) << out;
}

}  // namespace

namespace {

// A libtorch error wrapped into pd::Error keeps its message and drops the C++ frames.
TEST(DrapeRobustness, ModelLoadErrorsCarryNoBacktrace) {
  const TempDir tmp("pd_model_backtrace");
  const std::string path = (tmp.dir / "m.pt").string();
  pd::DrapeModel m = pd::make_drape_model(tiny_config(), 2, 0.1, 1);
  pd::save_drape_model(m, path);
  std::string bytes = pd::read_file(path);
  bytes.resize(bytes.size() / 2);  // a truncated archive
  pd::write_file_atomic(path, bytes);
  try {
    pd::load_drape_model(path);
    ADD_FAILURE() << "expected pd::Error";
  } catch (const pd::Error& e) {
    const std::string msg = e.what();
    EXPECT_TRUE(has(msg, path)) << msg;
    EXPECT_FALSE(has(msg, "frame #")) << msg;
    EXPECT_FALSE(has(msg, "Exception raised from")) << msg;
  }
  EXPECT_EQ(pd::without_backtrace("bad thing\nException raised from f at x.cpp:1 (most recent call first):\nframe #0: g"),
            "bad thing");
}

}  // namespace
