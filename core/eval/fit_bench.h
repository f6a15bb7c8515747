// `pointdrape bench fit-body` / `bench fit-outfit`: timings of the fitting stages on
// the bundled sample (assets/samples/), figures for docs/BENCHMARKS.md.
#pragma once
#include <string>

#include <nlohmann/json.hpp>

namespace pd {

struct BenchFitOptions {
  int runs = 3;
  std::string model;       // draping model ("" = default)
  std::string sample_dir;  // "" = assets/samples
};

nlohmann::json bench_fit_body(const BenchFitOptions& options);    // median seconds, reproj px
nlohmann::json bench_fit_outfit(const BenchFitOptions& options);  // median seconds, mask IoU, points

}  // namespace pd
