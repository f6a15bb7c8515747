// Draping network (see network.h). Point features are point-major (B,N,C);
// grids are channels-last, so splat/slice (core/drape/ops.h) touch contiguous
// channel vectors and the grid convolution runs on channels-last tensors.
#include "core/drape/network.h"

#include <torch/torch.h>

#include <omp.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/body/body_model.h"
#include "core/drape/ops.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/json.h"

namespace pd {
namespace {

using nlohmann::json;

torch::Tensor uniform_param(std::initializer_list<int64_t> shape, double bound) {
  return torch::empty(shape).uniform_(-bound, bound);
}

// Point-wise linear map x (B,N,C) -> (B,N,K) = x w^T as a 1x1 convolution of the
// point-major features seen as a channels-last (B,C,1,N) image: oneDNN runs it
// (forward and input gradient) faster than the BLAS matmul, and without a
// weight gradient when the weight is frozen.
torch::Tensor pointwise(const torch::Tensor& x, const torch::Tensor& w) {
  const int64_t B = x.size(0), N = x.size(1), C = x.size(2), K = w.size(0);
  torch::Tensor img = x.contiguous().view({B, 1, N, C}).permute({0, 3, 1, 2});
  torch::Tensor y = torch::conv2d(img, w.view({K, C, 1, 1}).contiguous(at::MemoryFormat::ChannelsLast));
  return y.permute({0, 2, 3, 1}).reshape({B, N, K});
}

// Runs the calling thread's OpenMP / BLAS / oneDNN work on that thread only
// (the thread count is a per-thread OpenMP setting). One 8192-point forward is
// a chain of ~150 short kernels: on two cores, waking a second thread for each
// costs more than it saves, and it takes the core the UI thread is drawing on.
struct SerialScope {
  int saved = omp_get_max_threads();
  SerialScope() { omp_set_num_threads(1); }
  ~SerialScope() { omp_set_num_threads(saved); }
};

constexpr int64_t kSerialInferencePoints = 16384;  // single forwards up to this many points run serially

}  // namespace

DrapeConfig parse_drape_config(const std::string& text, const std::string& where) {
  json j = parse_json(text, where);
  check_config_version(j, where);
  DrapeConfig c;
  c.json = text;
  auto get_int = [&](const json& o, const char* key, int def, int lo) {
    if (!o.contains(key)) return def;
    if (!o[key].is_number_integer()) throw_error(where + ": field '" + key + "'", "expected an integer");
    const int v = get_checked<int>(o[key], where + ": field '" + key + "'");
    if (v < lo) throw_error(where + ": field '" + key + "'", "expected >= " + std::to_string(lo) + ", got " + std::to_string(v));
    return v;
  };
  c.name = j.value("name", std::string("drape"));
  c.code_dim = get_int(j, "code_dim", 8, 1);
  c.width = get_int(j, "width", 64, 1);
  c.output_hidden = get_int(j, "output_hidden", c.width, 1);
  c.output_residual = j.value("output_residual", true);
  if (j.contains("key_scale")) c.key_scale = get_checked<float>(j["key_scale"], where + ": field 'key_scale'");
  if (j.contains("style_mlp")) {
    if (!j["style_mlp"].is_array() || j["style_mlp"].empty())
      throw_error(where + ": field 'style_mlp'", "expected a non-empty array of layer widths");
    c.style_mlp = get_checked<std::vector<int>>(j["style_mlp"], where + ": field 'style_mlp'");
  }
  if (!j.contains("blocks") || !j["blocks"].is_array())
    throw_error(where + ": field 'blocks'", "expected an array of block type names");
  const json types = j.value("block_types", json::object());
  for (const auto& name : j["blocks"]) {
    if (!name.is_string()) throw_error(where + ": field 'blocks'", "expected block type names (strings)");
    const std::string n = name.get<std::string>();
    if (!types.contains(n)) throw_error(where + ": field 'blocks'", "block type '" + n + "' is not in 'block_types'");
    std::vector<DrapeHeadSpec> heads;
    for (const auto& h : types[n]) {
      DrapeHeadSpec s;
      s.dim = get_int(h, "dim", 2, 2);
      s.grid = get_int(h, "grid", 64, 2);
      s.features = get_int(h, "features", 16, 1);
      if (s.dim > 3) throw_error(where + ": block type '" + n + "'", "head dim must be 2 or 3");
      heads.push_back(s);
    }
    if (heads.empty()) throw_error(where + ": block type '" + n + "'", "has no heads");
    c.blocks.push_back(heads);
  }
  return c;
}

DrapeConfig load_drape_config(const std::string& path) { return parse_drape_config(read_file(path), path); }

torch::Tensor project_to_unit_ball(const torch::Tensor& codes) {
  return codes / codes.norm(2, -1, true).clamp_min(1.0);
}

int DrapeNetImpl::add_adain(int channels) {
  const int off = adain_total_;
  adain_channels_.push_back(channels);
  adain_total_ += channels;
  return off;
}

namespace drape_ops {
std::string kernel_isa_problem(bool has_avx2, bool has_fma) {
#if PD_DRAPE_KERNELS_AVX2
  if (has_avx2 && has_fma) return {};
  std::string missing = !has_avx2 && !has_fma ? "AVX2 and FMA" : !has_avx2 ? "AVX2" : "FMA";
  return "this CPU lacks " + missing +
         ", which this build's draping kernels need (x86-64 with AVX2 and FMA: Intel since 2013, AMD since 2015)";
#else
  (void)has_avx2;
  (void)has_fma;
  return {};
#endif
}

std::string kernel_isa_problem() {
#if PD_DRAPE_KERNELS_AVX2
  __builtin_cpu_init();
  return kernel_isa_problem(__builtin_cpu_supports("avx2"), __builtin_cpu_supports("fma"));
#else
  return {};
#endif
}
}  // namespace drape_ops

DrapeNetImpl::DrapeNetImpl(const DrapeConfig& config) : config_(config) {
  if (const std::string why = drape_ops::kernel_isa_problem(); !why.empty()) throw_error("draping network", why);
  const int C = config.width;
  int prev = config.code_dim;
  for (size_t i = 0; i < config.style_mlp.size(); ++i) {
    const int w = config.style_mlp[i];
    mlp_w_.push_back(register_parameter("mlp" + std::to_string(i) + "_w", uniform_param({w, prev}, std::sqrt(6.0 / prev))));
    mlp_b_.push_back(register_parameter("mlp" + std::to_string(i) + "_b", torch::zeros({w})));
    prev = w;
  }
  const int style_dim = prev;
  const double bc = 1.0 / std::sqrt(static_cast<double>(C));
  stem_w_ = register_parameter("stem_w", uniform_param({C, 3}, 1.0));
  adain_stem_ = add_adain(C);
  for (size_t bi = 0; bi < config.blocks.size(); ++bi) {
    Block b;
    int sum_f = 0, kv_rows = 0;
    for (size_t hi = 0; hi < config.blocks[bi].size(); ++hi) {
      const DrapeHeadSpec& s = config.blocks[bi][hi];
      const std::string p = "b" + std::to_string(bi) + "h" + std::to_string(hi) + "_";
      Head h;
      h.spec = s;
      const int f = s.features;
      h.kv_offset = kv_rows;
      kv_rows += 3 + f;
      h.delta_b = register_parameter(p + "delta_b", torch::zeros({3}));
      h.offset_scale = register_parameter(p + "offset_scale", torch::zeros({1}));
      h.key_w = register_parameter(p + "key_w", torch::eye(3) * config.key_scale);
      h.key_b = register_parameter(p + "key_b", torch::zeros({3}));
      const int64_t taps = s.dim == 2 ? 9 : 27;
      const double bk = std::sqrt(3.0 / (f * taps));
      if (s.dim == 2)
        h.conv_w = register_parameter(p + "conv_w", uniform_param({f, f, 3, 3}, bk));
      else
        h.conv_w = register_parameter(p + "conv_w", uniform_param({f, f, 3, 3, 3}, bk));
      h.adain_values = add_adain(f);
      h.adain_out = add_adain(f);
      sum_f += f;
      b.heads.push_back(h);
    }
    const std::string p = "b" + std::to_string(bi) + "_";
    b.kv_w = register_parameter(p + "kv_w", uniform_param({kv_rows, C}, std::sqrt(3.0) * bc));
    b.union_w = register_parameter(p + "union_w", uniform_param({C, sum_f}, std::sqrt(3.0 / sum_f)));
    b.adain_union = add_adain(C);
    blocks_.push_back(b);
  }
  const int H = config.output_hidden;
  out1_w_ = register_parameter("out1_w", uniform_param({H, C}, std::sqrt(3.0) * bc));
  adain_out_ = add_adain(H);
  const double scale_out = config.output_residual ? 0.01 : 1.0;
  out2_w_ = register_parameter("out2_w", uniform_param({3, H}, scale_out / std::sqrt(static_cast<double>(H))));
  out2_b_ = register_parameter("out2_b", torch::zeros({3}));
  // One linear map style -> all AdaIN (gamma, beta) pairs; small init so that
  // the untrained network starts near plain instance norm.
  adain_w_ = register_parameter("adain_w", uniform_param({2 * adain_total_, style_dim}, 0.1 / std::sqrt(style_dim)));
  adain_b_ = register_parameter("adain_b", torch::zeros({2 * adain_total_}));
}

void DrapeNetImpl::grow_from(const DrapeNetImpl& src, float gain, const std::string& where) {
  const DrapeConfig &c = config_, &o = src.config_;
  const auto same_head = [](const DrapeHeadSpec& a, const DrapeHeadSpec& b) {
    return a.dim == b.dim && a.grid == b.grid && a.features == b.features;
  };
  bool prefix = o.blocks.size() <= c.blocks.size();
  for (size_t i = 0; prefix && i < o.blocks.size(); ++i) {
    prefix = o.blocks[i].size() == c.blocks[i].size();
    for (size_t h = 0; prefix && h < o.blocks[i].size(); ++h) prefix = same_head(o.blocks[i][h], c.blocks[i][h]);
  }
  if (!prefix || c.code_dim != o.code_dim || c.width != o.width || c.output_hidden != o.output_hidden ||
      c.output_residual != o.output_residual || c.style_mlp != o.style_mlp)
    throw_error(where, "network config '" + c.name + "' is not '" + o.name +
                           "' with blocks appended (same code_dim, width, style_mlp, output and first " +
                           std::to_string(o.blocks.size()) + " blocks)");
  torch::NoGradGuard ng;
  // Every parameter but the AdaIN table has the same name and shape in both networks.
  auto from = src.named_parameters();
  for (auto& p : named_parameters()) {
    if (p.key() == "adain_w" || p.key() == "adain_b" || !from.contains(p.key())) continue;
    p.value().copy_(from[p.key()]);
  }
  // The AdaIN table: src's layers are this network's first ones (stem and src's blocks) and its
  // last (the output layer); the appended blocks' layers lie between.
  const size_t Ls = src.adain_channels_.size(), Ld = adain_channels_.size();
  const int Ts = src.adain_total_, Td = adain_total_;
  const auto copy_layer = [&](int off_src, int off_dst, int n) {
    for (int half = 0; half < 2; ++half) {  // gammas, then betas
      adain_w_.narrow(0, half * Td + off_dst, n).copy_(src.adain_w_.narrow(0, half * Ts + off_src, n));
      adain_b_.narrow(0, half * Td + off_dst, n).copy_(src.adain_b_.narrow(0, half * Ts + off_src, n));
    }
  };
  int off = 0;
  for (size_t l = 0; l + 1 < Ls; ++l) {
    copy_layer(off, off, src.adain_channels_[l]);
    off += src.adain_channels_[l];
  }
  copy_layer(Ts - src.adain_channels_[Ls - 1], Td - adain_channels_[Ld - 1], adain_channels_[Ld - 1]);
  const int C = c.width;
  for (size_t bi = o.blocks.size(); bi < blocks_.size(); ++bi) {
    const int u = blocks_[bi].adain_union;
    adain_w_.narrow(0, u, C).zero_();
    adain_b_.narrow(0, u, C).fill_(gain - 1.0f);
    adain_w_.narrow(0, Td + u, C).zero_();
    adain_b_.narrow(0, Td + u, C).zero_();
  }
}

int64_t DrapeNetImpl::num_parameters() const {
  int64_t n = 0;
  for (const auto& p : parameters()) n += p.numel();
  return n;
}

torch::Tensor DrapeNetImpl::head_forward(Head& h, const torch::Tensor& delta_raw, const torch::Tensor& values,
                                         const torch::Tensor& p, const torch::Tensor& ab) {
  const int f = h.spec.features, G = h.spec.grid, D = h.spec.dim;
  const int64_t B = values.size(0);
  const int T = adain_total_;
  torch::Tensor delta = delta_raw + h.delta_b;
  torch::Tensor v = values;
  torch::Tensor g = drape_ops::grid_keys(p, delta, h.offset_scale, h.key_w, h.key_b, D, G);  // (B,N,D)
  v = drape_ops::adain(v, ab.narrow(1, h.adain_values, f), ab.narrow(1, T + h.adain_values, f), false);
  const bool grad = torch::GradMode::is_enabled() && g.requires_grad();
  drape_ops::Taps taps = drape_ops::grid_taps(g, D, G, grad);
  torch::Tensor grid = drape_ops::splat(v, g, taps);  // (B,cells,f)
  torch::Tensor conv;
  if (D == 2) {
    torch::Tensor img = grid.view({B, G, G, f}).permute({0, 3, 1, 2});  // channels-last NCHW
    conv = torch::conv2d(img, h.conv_w.contiguous(at::MemoryFormat::ChannelsLast), {}, 1, 1);
    conv = conv.permute({0, 2, 3, 1}).reshape({B, G * G, f});
  } else {
    conv = drape_ops::conv3x3x3_channels_last(grid, h.conv_w, {}, B, G, f);
  }
  // Slicing reuses the splat's taps (a gather); no bias: the AdaIN after it cancels one.
  torch::Tensor y = drape_ops::slice(conv, g, taps);
  return drape_ops::adain(y, ab.narrow(1, h.adain_out, f), ab.narrow(1, T + h.adain_out, f), true);
}

torch::Tensor DrapeNetImpl::forward(const torch::Tensor& points, const torch::Tensor& codes) {
  if (points.dim() != 3 || points.size(2) != 3)
    throw_error("DrapeNet::forward", "points must be (B,N,3), got " + std::to_string(points.dim()) + "-D");
  if (points.size(1) < 1) throw_error("DrapeNet::forward", "points must be (B,N,3) with N >= 1, got N = 0");
  if (codes.dim() != 2 || codes.size(1) != config_.code_dim || codes.size(0) != points.size(0))
    throw_error("DrapeNet::forward", "codes must be (B," + std::to_string(config_.code_dim) + ") with B = " +
                                         std::to_string(points.size(0)));
  const int C = config_.width, T = adain_total_;
  torch::Tensor p = points.to(torch::kFloat32).contiguous();
  torch::Tensor s = project_to_unit_ball(codes.to(torch::kFloat32));
  for (size_t i = 0; i < mlp_w_.size(); ++i) s = torch::relu(torch::nn::functional::linear(s, mlp_w_[i], mlp_b_[i]));
  torch::Tensor ab = torch::nn::functional::linear(s, adain_w_, adain_b_);  // (B, 2T): gammas then betas
  if (!force_autograd_path_) {
    const bool grad = torch::GradMode::is_enabled();
    if (!grad || (!p.requires_grad() && weights_frozen())) {
      // Only the codes can need a gradient: the fused code-gradient path, or
      // when nothing needs one the fused inference path.
      if (grad && ab.requires_grad()) return forward_code_grad(p, ab);
      if (p.size(0) * p.size(1) > kSerialInferencePoints) return forward_infer(p, ab);
      SerialScope serial;
      return forward_infer(p, ab);
    }
  }
  torch::Tensor x = drape_ops::adain(torch::matmul(p, stem_w_.t()), ab.narrow(1, adain_stem_, C),
                                     ab.narrow(1, T + adain_stem_, C), true);
  for (Block& b : blocks_) {
    torch::Tensor kv = pointwise(x, b.kv_w);  // (B,N,sum(3+f))
    // One split into every head's key offsets and values: its backward assembles
    // kv's gradient in one concatenation (a narrow per piece would zero-fill and
    // add a full (B,N,sum(3+f)) tensor each).
    std::vector<int64_t> sizes;
    for (const Head& h : b.heads) sizes.insert(sizes.end(), {3, h.spec.features});
    std::vector<torch::Tensor> parts = kv.split_with_sizes(sizes, 2);
    std::vector<torch::Tensor> hs;
    for (size_t i = 0; i < b.heads.size(); ++i) hs.push_back(head_forward(b.heads[i], parts[2 * i], parts[2 * i + 1], p, ab));
    torch::Tensor u = hs.size() == 1 ? hs[0] : torch::cat(hs, 2);
    u = drape_ops::adain(pointwise(u, b.union_w), ab.narrow(1, b.adain_union, C),
                         ab.narrow(1, T + b.adain_union, C), true);
    x = x + u;
  }
  const int H = config_.output_hidden;
  torch::Tensor o = drape_ops::adain(pointwise(x, out1_w_), ab.narrow(1, adain_out_, H),
                                     ab.narrow(1, T + adain_out_, H), true);
  o = torch::nn::functional::linear(o, out2_w_, out2_b_);
  return config_.output_residual ? p + o : o;
}

torch::Tensor DrapeNetImpl::forward_infer(const torch::Tensor& p, const torch::Tensor& ab_in) {
  const int C = config_.width, T = adain_total_;
  torch::Tensor ab = ab_in.contiguous();
  auto gam = [&](int off, int n) { return ab.narrow(1, off, n); };
  auto bet = [&](int off, int n) { return ab.narrow(1, T + off, n); };
  torch::Tensor x = drape_ops::adain(torch::matmul(p, stem_w_.t()), gam(adain_stem_, C), bet(adain_stem_, C), true);
  const int64_t B = p.size(0), N = p.size(1);
  for (Block& b : blocks_) {
    torch::Tensor kv = torch::matmul(x, b.kv_w.t());  // (B,N,sum(3+f))
    int64_t F = 0;
    for (Head& h : b.heads) F += h.spec.features;
    torch::Tensor U = torch::empty({B, N, F}, p.options());
    int64_t col = 0;
    for (Head& h : b.heads) {
      const int f = h.spec.features, G = h.spec.grid;
      drape_ops::Taps taps;
      torch::Tensor grid = drape_ops::head_splat_infer(kv, h.kv_offset, f, p, h.delta_b, h.offset_scale, h.key_w,
                                                       h.key_b, h.spec.dim, G, gam(h.adain_values, f),
                                                       bet(h.adain_values, f), taps);
      torch::Tensor conv;
      if (h.spec.dim == 2) {
        torch::Tensor img = grid.view({B, G, G, f}).permute({0, 3, 1, 2});
        conv = torch::conv2d(img, h.conv_w.contiguous(at::MemoryFormat::ChannelsLast), {}, 1, 1);
        conv = conv.permute({0, 2, 3, 1}).reshape({B, G * G, f});
      } else {
        conv = drape_ops::conv3x3x3_channels_last(grid, h.conv_w, {}, B, G, f);
      }
      drape_ops::head_slice_infer(conv, taps, gam(h.adain_out, f), bet(h.adain_out, f), U, col);
      col += f;
    }
    torch::Tensor u = torch::matmul(U, b.union_w.t());
    drape_ops::adain_relu_residual_infer(u, gam(b.adain_union, C), bet(b.adain_union, C), x);
  }
  const int H = config_.output_hidden;
  torch::Tensor o = drape_ops::adain(torch::matmul(x, out1_w_.t()), gam(adain_out_, H), bet(adain_out_, H), true);
  o = torch::nn::functional::linear(o, out2_w_, out2_b_);
  return config_.output_residual ? p + o : o;
}

torch::Tensor CanonicalFrame::to_canonical(const torch::Tensor& world) const {
  return torch::bmm(world - t, R);  // rows: (p - t) R = (R^T (p - t))^T
}

torch::Tensor CanonicalFrame::to_world(const torch::Tensor& canonical) const {
  return torch::bmm(canonical, R.transpose(1, 2)) + t;
}

CanonicalFrame canonical_frame(const torch::Tensor& body_points, const torch::Tensor& global_orient) {
  if (body_points.dim() != 3 || body_points.size(2) != 3)
    throw_error("canonical_frame", "body points must be (B,N,3)");
  if (global_orient.dim() != 2 || global_orient.size(1) != 3 || global_orient.size(0) != body_points.size(0))
    throw_error("canonical_frame", "global orientation must be (B,3) axis-angle");
  CanonicalFrame f;
  f.R = axis_angle_to_matrix(global_orient.to(torch::kFloat32));  // (B,3,3)
  f.t = body_points.to(torch::kFloat32).mean(1, true);
  return f;
}

torch::Tensor drape_world(DrapeNet& net, const torch::Tensor& body_points, const torch::Tensor& global_orient,
                          const torch::Tensor& codes) {
  CanonicalFrame f = canonical_frame(body_points, global_orient);
  return f.to_world(net->forward(f.to_canonical(body_points.to(torch::kFloat32)), codes));
}

}  // namespace pd
