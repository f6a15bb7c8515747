#include "core/body/body_info.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <random>

#include "core/body/body.h"
#include "core/body/body_model.h"
#include "core/body/marching_cubes.h"

namespace pd {

nlohmann::json body_info(const std::string& path) {
  BodyModel m = load_body_model(path);
  torch::Tensor f = m.faces.to(torch::kInt64).contiguous();
  std::vector<std::array<int, 3>> faces(static_cast<size_t>(f.size(0)));
  auto fa = f.accessor<int64_t, 2>();
  for (int64_t i = 0; i < f.size(0); ++i) faces[i] = {static_cast<int>(fa[i][0]), static_cast<int>(fa[i][1]), static_cast<int>(fa[i][2])};
  torch::Tensor y = m.v_template.select(1, 1);
  nlohmann::json j;
  j["path"] = path;
  j["vertices"] = m.num_vertices();
  j["faces"] = f.size(0);
  j["joints"] = kNumJoints;
  j["betas"] = m.num_betas();
  j["drape_points"] = m.drape_indices.size(0);
  j["drape_cloud"] = m.drape_pairs.size(0);
  j["height_m"] = (y.max() - y.min()).item<double>();
  j["watertight"] = is_watertight(faces, m.num_vertices());
  j["posedirs"] = m.posedirs.defined();
  nlohmann::json lm = nlohmann::json::object();
  for (const auto& [name, idx] : m.landmarks) lm[name] = idx;
  j["landmarks"] = lm;
  return j;
}

nlohmann::json bench_lbs(const std::string& path, int iterations, uint64_t seed) {
  Body body(path);
  std::mt19937_64 gen(seed);
  std::normal_distribution<float> nd(0.0f, 1.0f);
  std::vector<BodyParams> params(static_cast<size_t>(std::max(1, iterations)));
  for (auto& p : params) {
    for (float& a : p.pose) a = 0.3f * nd(gen);
    for (float& b : p.betas) b = nd(gen);
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::vector<double> fast, slow;
  PosedBody sink;
  for (int w = 0; w < 3; ++w) sink = body.pose(params[0]);
  for (const auto& p : params) {
    auto t0 = std::chrono::steady_clock::now();
    sink = body.pose(p);
    auto t1 = std::chrono::steady_clock::now();
    fast.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  torch::NoGradGuard ng;
  const BodyModel& m = body.model();
  for (size_t i = 0; i < params.size() + 3; ++i) {
    const BodyParams& p = params[i % params.size()];
    torch::Tensor pose = torch::from_blob(const_cast<float*>(p.pose.data()), {1, 72}, torch::kFloat32);
    torch::Tensor betas = torch::from_blob(const_cast<float*>(p.betas.data()), {1, 10}, torch::kFloat32)
                              .narrow(1, 0, std::min(10, m.num_betas()));
    torch::Tensor trans = torch::zeros({1, 3});
    auto t0 = std::chrono::steady_clock::now();
    LbsOutput o = lbs(m, betas, pose, trans);
    auto t1 = std::chrono::steady_clock::now();
    if (i >= 3) slow.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  nlohmann::json j;
  j["body"] = path;
  j["vertices"] = body.num_vertices();
  j["iterations"] = params.size();
  j["fast_ms_median"] = median(fast);
  j["torch_ms_median"] = median(slow);
  j["torch_threads"] = torch::get_num_threads();
  j["target_ms"] = 1.0;
  return j;
}

}  // namespace pd
