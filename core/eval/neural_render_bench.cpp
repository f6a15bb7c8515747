// bench neural-render (see neural_render_bench.h). The scene: the default body's template
// mesh seen from the front, filling the frame's height, and its 8192 draping-network points
// (on the body surface, so they pass the occlusion test) with random descriptors.
#include "core/eval/neural_render_bench.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <time.h>

#include "core/appearance/point_raster.h"
#include "core/appearance/renderer.h"
#include "core/body/body.h"
#include "core/body/body_model.h"
#include "core/util/error.h"

namespace pd {
namespace {

double now_ms() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Process CPU time (all threads), ms: on a shared machine wall time includes waiting for a core.
double process_cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

struct BenchScene {
  std::vector<float> vertices, points;
  std::vector<unsigned> faces;
  torch::Tensor point_desc, vertex_desc;  // (8192,16), (V,16)
};

BenchScene bench_scene() {
  const BodyModel model = load_body_model(default_body_path());
  BenchScene s;
  const torch::Tensor v = model.v_template.contiguous();
  s.vertices.assign(v.data_ptr<float>(), v.data_ptr<float>() + v.numel());
  const torch::Tensor f = model.faces.to(torch::kInt64).contiguous();
  for (int64_t i = 0; i < f.numel(); ++i) s.faces.push_back(unsigned(f.data_ptr<int64_t>()[i]));
  const torch::Tensor p = drape_points(model, v.unsqueeze(0)).squeeze(0).contiguous();
  s.points.assign(p.data_ptr<float>(), p.data_ptr<float>() + p.numel());
  torch::manual_seed(0);
  s.point_desc = torch::randn({p.size(0), 16});
  s.vertex_desc = torch::randn({v.size(0), 16});
  return s;
}

// A front camera whose image of `size` pixels holds the body's height with a 10% margin.
Camera bench_camera(const BenchScene& s, int size) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (size_t i = 1; i < s.vertices.size(); i += 3) lo = std::min(lo, double(s.vertices[i])), hi = std::max(hi, double(s.vertices[i]));
  const double depth = 3.0, focal = 0.9 * size * depth / (hi - lo);
  Camera c = Camera::front_view(size, size, focal, depth);
  c.cy += focal * 0.5 * (lo + hi) / depth;  // world +Y up is image up: centre the body
  return c;
}

}  // namespace

nlohmann::json bench_neural_render(const NeuralRenderBenchOptions& o) {
  if (o.repeats < 1 || o.warmup < 0) throw_error("bench neural-render: --repeats/--warmup", "repeats >= 1, warmup >= 0");
  for (int size : o.sizes)
    if (size < 16 || size > 4096) throw_error("bench neural-render: sizes", "16 to 4096 pixels");
  torch::InferenceMode inference;
  const BenchScene scene = bench_scene();
  auto load = [](const std::string& path) {
    NeuralRenderer r(load_renderer_config(path));
    r->eval();
    r->fold_batchnorm();
    return r;
  };
  const std::string shipped_path = o.shipped_config.empty() ? default_renderer_config_path() : o.shipped_config;
  const std::string paper_path = o.paper_config.empty() ? paper_renderer_config_path() : o.paper_config;
  NeuralRenderer shipped = load(shipped_path), paper = load(paper_path);
  nlohmann::json out;
  out["bench"] = "neural-render";
  out["points"] = scene.points.size() / 3;
  out["repeats"] = o.repeats;
  out["threads"] = torch::get_num_threads();
  out["shipped_config"] = shipped->config().json;
  out["paper_config"] = paper->config().json;
  auto count = [](NeuralRenderer& r) {
    int64_t n = 0;
    for (const auto& t : r->parameters()) n += t.numel();
    return n;
  };
  out["shipped_parameters"] = count(shipped);
  out["paper_parameters"] = count(paper);
  for (int size : o.sizes) {
    const Camera cam = bench_camera(scene, size);
    // The rasteriser's part of a frame: body layer, body descriptors, points, renderer input
    // (ms of each part accumulated in `parts`).
    std::vector<std::vector<double>> parts(4);
    auto raster_frame = [&] {
      const double a = now_ms();
      const BodyRaster body = raster_body(cam, scene.vertices, scene.faces);
      const double b = now_ms();
      const PointRaster bd = body_descriptor_image(body, scene.vertex_desc);
      const double c = now_ms();
      const PointRaster p = rasterize_points(cam, scene.points, scene.point_desc, &body.depth);
      const double d = now_ms();
      torch::Tensor x = renderer_input(p, bd).permute({2, 0, 1}).unsqueeze(0);  // (1,18,H,W), channels-last memory
      const double e = now_ms();
      for (auto [k, t] : {std::pair<int, double>{0, b - a}, {1, c - b}, {2, d - c}, {3, e - d}}) parts[size_t(k)].push_back(t);
      return x;
    };
    const torch::Tensor x_shipped = torch::randn({1, shipped->config().in_channels, size, size})
                                        .contiguous(torch::MemoryFormat::ChannelsLast);
    const torch::Tensor x_paper =
        torch::randn({1, paper->config().in_channels, size, size}).contiguous(torch::MemoryFormat::ChannelsLast);
    std::vector<double> t_raster, t_shipped, t_paper, c_shipped, c_paper;
    for (int i = 0; i < o.warmup + o.repeats; ++i) {
      const double t0 = now_ms();
      const torch::Tensor x = raster_frame();
      const double t1 = now_ms(), c1 = process_cpu_ms();
      shipped->forward(x.size(1) == shipped->config().in_channels ? x : x_shipped);
      const double t2 = now_ms(), c2 = process_cpu_ms();
      paper->forward(x_paper);
      const double t3 = now_ms(), c3 = process_cpu_ms();
      if (i < o.warmup) continue;
      t_raster.push_back(t1 - t0);
      t_shipped.push_back(t2 - t1);
      t_paper.push_back(t3 - t2);
      c_shipped.push_back(c2 - c1);
      c_paper.push_back(c3 - c2);
    }
    const double r = median_of(t_raster), s = median_of(t_shipped), p = median_of(t_paper);
    nlohmann::json j;
    j["shipped_ms"] = s;
    j["paper_ms"] = p;
    j["paper_over_shipped"] = p / s;
    j["shipped_fps"] = 1000.0 / s;
    j["shipped_cpu_ms"] = median_of(c_shipped);  // CPU time of all threads per frame
    j["paper_cpu_ms"] = median_of(c_paper);
    j["raster_ms"] = r;
    j["raster_parts_ms"] = {{"body_raster", median_of(parts[0])}, {"body_descriptors", median_of(parts[1])},
                            {"points", median_of(parts[2])}, {"renderer_input", median_of(parts[3])}};
    j["raster_share"] = r / (r + s);  // of a full shipped frame (raster + renderer)
    j["frame_ms"] = r + s;
    out[std::to_string(size)] = j;
  }
  return out;
}

}  // namespace pd
