// bench neural-render: one JSON object with both renderers timed per size, their ratio and
// the rasteriser's share (one timed frame each: the figures' shape, not their values).
#include <gtest/gtest.h>

#include "core/eval/neural_render_bench.h"
#include "core/util/error.h"

namespace pd {
namespace {

TEST(NeuralRenderBench, ReportsBothRenderersPerSize) {
  NeuralRenderBenchOptions o;
  o.repeats = 1;
  o.warmup = 0;
  o.sizes = {48, 72};  // small frames keep the test fast; the command times 256 and 512
  const nlohmann::json j = bench_neural_render(o);
  EXPECT_EQ(j.at("bench"), "neural-render");
  EXPECT_EQ(j.at("points"), 8192);
  EXPECT_EQ(j.at("shipped_config").at("in_channels"), 18);
  EXPECT_EQ(j.at("paper_config").at("in_channels"), 17);
  EXPECT_LT(j.at("shipped_parameters").get<int64_t>(), j.at("paper_parameters").get<int64_t>());
  for (const char* size : {"48", "72"}) {
    const nlohmann::json& s = j.at(size);
    EXPECT_GT(s.at("shipped_ms").get<double>(), 0.0) << size;
    EXPECT_GT(s.at("paper_ms").get<double>(), 0.0) << size;
    EXPECT_NEAR(s.at("paper_over_shipped").get<double>(),
                s.at("paper_ms").get<double>() / s.at("shipped_ms").get<double>(), 1e-9);
    const double share = s.at("raster_share").get<double>();
    EXPECT_GT(share, 0.0);
    EXPECT_LT(share, 1.0);
  }
  o.repeats = 0;
  EXPECT_THROW(bench_neural_render(o), Error);
  o.repeats = 1;
  o.sizes = {8};
  EXPECT_THROW(bench_neural_render(o), Error);
}

}  // namespace
}  // namespace pd
