#include "core/eval/fit_bench.h"

#include <algorithm>
#include <thread>
#include <vector>

#include "core/fit/fit_pipeline.h"
#include "core/util/files.h"
#include "core/util/runtime.h"

namespace pd {

namespace {

FitRequest sample_request(const BenchFitOptions& o) {
  std::string dir = o.sample_dir.empty() ? asset_path("samples") : o.sample_dir;
  FitRequest r;
  r.image = dir + "/sample.png";
  r.mask = dir + "/sample_mask.png";
  r.keypoints = dir + "/sample_keypoints.json";
  r.model_path = o.model;
  return r;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
}

}  // namespace

nlohmann::json bench_fit_body(const BenchFitOptions& o) {
  FitRequest r = sample_request(o);
  r.fit_outfit = false;
  std::vector<double> t;
  double reproj = 0;
  run_fit(r);  // warm-up: builds the pose prior once per process
  for (int i = 0; i < std::max(1, o.runs); ++i) {
    FitSession s = run_fit(r);
    t.push_back(s.seconds_body);
    reproj = s.reproj_px;
  }
  return {{"bench", "fit-body"}, {"seconds_median", median(t)}, {"runs", t.size()}, {"reproj_px", reproj},
          {"threads", runtime_threads()}, {"input", r.image}};
}

nlohmann::json bench_fit_outfit(const BenchFitOptions& o) {
  FitRequest r = sample_request(o);
  std::vector<double> t, total;
  double iou = 0;
  std::string model;
  size_t points = 0;
  for (int i = 0; i < std::max(1, o.runs); ++i) {
    FitSession s = run_fit(r);
    t.push_back(s.seconds_outfit);
    total.push_back(s.seconds);
    iou = s.mask_iou;
    model = s.model_source;
    points = s.points.size() / 3;
  }
  return {{"bench", "fit-outfit"}, {"seconds_median", median(t)}, {"fit_seconds_median", median(total)},
          {"runs", t.size()}, {"mask_iou", iou}, {"points", points}, {"model", model},
          {"threads", runtime_threads()}, {"input", r.image}};
}

}  // namespace pd
