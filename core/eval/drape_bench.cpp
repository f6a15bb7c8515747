// Draping-network speed benchmark (see drape_bench.h).
#include "core/eval/drape_bench.h"

#include <torch/torch.h>
#include <torch/csrc/autograd/profiler_legacy.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <time.h>

#include "core/drape/losses.h"
#include "core/drape/model_file.h"
#include "core/util/files.h"
#include "core/util/log.h"

namespace pd {
namespace {

// Process CPU time (all threads), ms: on a loaded machine wall time includes
// waiting for a core, CPU time does not.
double cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// A body-sized test cloud (canonical frame): 0.9 x 1.6 x 0.3 m box.
torch::Tensor bench_cloud(int n) {
  torch::manual_seed(0);
  return (torch::rand({1, n, 3}) - 0.5) * torch::tensor({0.9f, 1.6f, 0.3f});
}

struct Timing {
  double fwd = 0, fwd_cpu = 0, fb = 0;
};

Timing time_net(DrapeNet& net, int n, int repeats, bool backward) {
  torch::Tensor p = bench_cloud(n);
  torch::Tensor z = torch::randn({1, net->config().code_dim}) * 0.3;
  std::vector<double> fwd, fwd_cpu, fb;
  {
    torch::NoGradGuard ng;
    net->forward(p, z);  // warm-up
    for (int i = 0; i < repeats; ++i) {
      const double c0 = cpu_ms();
      auto t0 = std::chrono::steady_clock::now();
      torch::Tensor o = net->forward(p, z);
      fwd.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      fwd_cpu.push_back(cpu_ms() - c0);
    }
  }
  if (backward) {
    for (int i = 0; i < std::max(1, repeats / 2); ++i) {
      auto t0 = std::chrono::steady_clock::now();
      torch::Tensor o = net->forward(p, z);
      chamfer_squared(o, p).sum().backward();
      fb.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
  }
  return {median(fwd), median(fwd_cpu), median(fb)};
}

// The outfit fit's step: weights frozen, codes (B,d) require grad, a scalar
// loss on the output, backward to the codes. Median ms per step.
struct CodeGradTiming {
  double step = 0, forward = 0;  // median ms per step and of its forward part
};

CodeGradTiming time_code_grad(DrapeNet& net, int n, int batch, int repeats, const std::string& profile) {
  std::vector<bool> had;
  for (auto& q : net->parameters()) had.push_back(q.requires_grad()), q.set_requires_grad(false);
  torch::Tensor p = bench_cloud(n).expand({batch, -1, -1}).contiguous();
  torch::Tensor target = p + 0.02;
  double fwd_ms = 0;
  auto step = [&] {
    torch::Tensor z = (torch::randn({batch, net->config().code_dim}) * 0.3).set_requires_grad(true);
    auto t0 = std::chrono::steady_clock::now();
    torch::Tensor o = net->forward(p, z);
    fwd_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    (o - target).pow(2).sum().backward();
    return z.grad().abs().sum().item<double>();
  };
  step();  // warm-up
  std::vector<double> t, f;
  for (int i = 0; i < repeats; ++i) {
    auto t0 = std::chrono::steady_clock::now();
    step();
    t.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    f.push_back(fwd_ms);
  }
  if (!profile.empty()) {
    torch::autograd::profiler::RecordProfile guard(profile);
    step();
  }
  size_t i = 0;
  for (auto& q : net->parameters()) q.set_requires_grad(had[i++]);
  return {median(t), median(f)};
}

}  // namespace

nlohmann::json bench_drape(const DrapeBenchOptions& opt) {
  nlohmann::json out;
  DrapeNet shipped{nullptr};
  std::string model = opt.model.empty() ? default_drape_model_path() : opt.model;
  if (std::filesystem::exists(model)) {
    shipped = load_drape_model(model).net;
    out["model"] = model;
  } else {
    log_warning("bench drape: no model at ", model, "; timing assets/configs/drape_fast.json with random weights");
    torch::manual_seed(0);
    shipped = DrapeNet(load_drape_config(asset_path("configs/drape_fast.json")));
    out["model"] = "configs/drape_fast.json (random weights)";
  }
  torch::manual_seed(0);
  DrapeNet paper(load_drape_config(opt.paper_config.empty() ? asset_path("configs/drape_paper.json") : opt.paper_config));
  Timing a = time_net(shipped, opt.points, opt.repeats, opt.backward);
  Timing b = time_net(paper, opt.points, opt.paper_repeats, opt.backward);
  const std::string suffix = "_" + std::to_string(opt.points);
  out["ms_forward" + suffix] = a.fwd;
  out["paper_ms_forward" + suffix] = b.fwd;
  out["ratio"] = a.fwd > 0 ? b.fwd / a.fwd : 0.0;
  out["cpu_ms_forward" + suffix] = a.fwd_cpu;  // CPU time of all threads per forward
  out["paper_cpu_ms_forward" + suffix] = b.fwd_cpu;
  if (opt.backward) {
    out["ms_forward_backward" + suffix] = a.fb;
    out["paper_ms_forward_backward" + suffix] = b.fb;
  }
  if (!opt.profile.empty()) {  // one inference forward of the shipped model
    torch::NoGradGuard ng;
    torch::Tensor p = bench_cloud(opt.points), z = torch::randn({1, shipped->config().code_dim}) * 0.3;
    torch::autograd::profiler::RecordProfile guard(opt.profile + ".forward.json");
    shipped->forward(p, z);
  }
  if (opt.code_grad_batch > 0) {
    const std::string key = "ms_code_grad_b" + std::to_string(opt.code_grad_batch) + suffix;
    CodeGradTiming c = time_code_grad(shipped, opt.points, opt.code_grad_batch, std::max(1, opt.code_grad_repeats), opt.profile);
    out[key] = c.step;
    out[key + "_forward"] = c.forward;
  }
  out["config"] = shipped->config().name;
  out["parameters"] = shipped->num_parameters();
  out["paper_parameters"] = paper->num_parameters();
  out["threads"] = torch::get_num_threads();
  out["repeats"] = opt.repeats;
  out["points"] = opt.points;
  return out;
}

}  // namespace pd
