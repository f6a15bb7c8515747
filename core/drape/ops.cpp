// Fused CPU operators (see ops.h). Kernels work on raw float pointers and are
// parallelised with at::parallel_for (this file is compiled with OpenMP).
#include "core/drape/ops.h"
#include "core/drape/kernels.h"

#include <ATen/Parallel.h>
#include <ATen/record_function.h>
#include <torch/torch.h>

#include <cmath>
#include <vector>

#include "core/util/error.h"

// The kernels below are built for AVX2 + FMA (x86-64-v3): 0.80-0.94x the forward time of the
// baseline build (docs/BENCHMARKS.md). Nothing here runs before kernel_isa_problem() has been
// checked: every DrapeNet checks it when constructed (network.cpp, built for the baseline).
#if PD_DRAPE_KERNELS_AVX2
#pragma GCC push_options
#pragma GCC target("avx2,fma")
#endif
namespace pd::drape_ops {
namespace kernels {

using torch::autograd::AutogradContext;
using torch::autograd::tensor_list;

void check_float3(const torch::Tensor& t, const char* name, int64_t last) {
  if (!t.defined() || t.dim() != 3 || t.scalar_type() != torch::kFloat32 || (last > 0 && t.size(2) != last))
    throw_error(std::string("drape op argument '") + name + "'",
                "expected a float32 (B,N," + (last > 0 ? std::to_string(last) : std::string("C")) + ") tensor, got " +
                    (t.defined() ? std::string(t.toString()) + " " + std::to_string(t.dim()) + "-D" : "undefined"));
}

// ---------------------------------------------------------------- taps
void taps_kernel(const float* g, int64_t count, int dim, int G, int32_t* idx, float* w, float* dw) {
  const int T = 1 << dim;
  at::parallel_for(0, count, 2048, [&](int64_t b, int64_t e) {
    for (int64_t n = b; n < e; ++n)
      point_taps(g + n * dim, dim, G, idx + n * T, w + n * T, dw ? dw + n * T * dim : nullptr);
  });
}

// ---------------------------------------------------------------- splat / slice kernels
// Runs rows(b, e, base) over the N points, each call scattering into a grid of gsz floats at
// base, and leaves the sum in out. Thread 0 scatters into out, the others into partial grids
// added afterwards. Inside a parallel region (the code-gradient path runs one sample per
// thread) or for few points it runs serially into out: no partial grids.
template <class Rows>
void splat_rows(int64_t N, int64_t gsz, float* out, Rows&& rows) {
  const int nt = at::in_parallel_region() ? 1 : at::get_num_threads();
  if (nt <= 1 || N < 4096) {
    rows(int64_t{0}, N, out);
    return;
  }
  std::vector<float> partial(static_cast<size_t>(nt - 1) * gsz, 0.0f);
  at::parallel_for(0, N, (N + nt - 1) / nt, [&](int64_t b, int64_t e) {
    const int tid = at::get_thread_num();
    rows(b, e, tid == 0 ? out : partial.data() + static_cast<size_t>(tid - 1) * gsz);
  });
  at::parallel_for(0, gsz, 16384, [&](int64_t b, int64_t e) {
    for (int t = 0; t < nt - 1; ++t) {
      const float* src = partial.data() + static_cast<size_t>(t) * gsz;
#pragma omp simd
      for (int64_t i = b; i < e; ++i) out[i] += src[i];
    }
  });
}

// out (cells,f) += sum_n sum_t w[n,t] v[n,:] at idx[n,t], for one batch item.
void splat_kernel(const float* v, const int32_t* idx, const float* w, int64_t N, int T, int64_t f, int64_t cells,
                  float* out) {
  with_width(f, [&](auto F) {
    splat_rows(N, cells * F, out, [&](int64_t b, int64_t e, float* base) {
      for (int64_t n = b; n < e; ++n) {
        const float* vn = v + n * F;
        for (int k = 0; k < T; ++k) {
          float* dst = base + static_cast<int64_t>(idx[n * T + k]) * F;
          const float wk = w[n * T + k];
#pragma omp simd
          for (int64_t c = 0; c < F; ++c) dst[c] += wk * vn[c];
        }
      }
    });
  });
}

// splat_kernel of v plus, per point, grad_g (N,dim) = sum_t dw[n,t,:] <other[idx[n,t]], v[n]>
// (the backward of a slice: gradient to the sliced grid and to the keys in one pass).
void splat_key_grad_kernel(const float* v, const float* other, const int32_t* idx, const float* w, const float* dw,
                           int64_t N, int T, int dim, int64_t f, int64_t cells, float* out, float* grad_g) {
  splat_rows(N, cells * f, out, [&](int64_t b, int64_t e, float* base) {
    for (int64_t n = b; n < e; ++n) {
      const float* __restrict vn = v + n * f;
      float acc[3] = {0, 0, 0};
      for (int k = 0; k < T; ++k) {
        const int64_t cell = static_cast<int64_t>(idx[n * T + k]) * f;
        float* __restrict dst = base + cell;
        const float* __restrict src = other + cell;
        const float wk = w[n * T + k];
        float dot = 0.0f;
#pragma omp simd reduction(+ : dot)
        for (int64_t c = 0; c < f; ++c) {
          dst[c] += wk * vn[c];
          dot += src[c] * vn[c];
        }
        for (int d = 0; d < dim; ++d) acc[d] += dw[(n * T + k) * dim + d] * dot;
      }
      for (int d = 0; d < dim; ++d) grad_g[n * dim + d] = acc[d];
    }
  });
}

// slice_kernel of grid plus, per point, grad_g (N,dim) = sum_t dw[n,t,:] <grid[idx[n,t]], pv[n]>
// (the backward of a splat: gradient to the splatted values and to the keys in one gather).
void slice_key_grad_kernel(const float* grid, const float* pv, const int32_t* idx, const float* w, const float* dw,
                           int64_t N, int T, int dim, int64_t f, float* out, float* grad_g) {
  at::parallel_for(0, N, 512, [&](int64_t b, int64_t e) {
    for (int64_t n = b; n < e; ++n) {
      float* __restrict o = out + n * f;
      const float* __restrict p = pv + n * f;
      float acc[3] = {0, 0, 0};
      for (int64_t c = 0; c < f; ++c) o[c] = 0.0f;
      for (int k = 0; k < T; ++k) {
        const float* __restrict src = grid + static_cast<int64_t>(idx[n * T + k]) * f;
        const float wk = w[n * T + k];
        float dot = 0.0f;
#pragma omp simd reduction(+ : dot)
        for (int64_t c = 0; c < f; ++c) {
          o[c] += wk * src[c];
          dot += src[c] * p[c];
        }
        for (int d = 0; d < dim; ++d) acc[d] += dw[(n * T + k) * dim + d] * dot;
      }
      for (int d = 0; d < dim; ++d) grad_g[n * dim + d] = acc[d];
    }
  });
}

// out (N,f), rows ldo apart (0: f) = sum_t w[n,t] grid[idx[n,t],:].
void slice_kernel(const float* grid, const int32_t* idx, const float* w, int64_t N, int T, int64_t f, float* out,
                  int64_t ldo) {
  if (ldo == 0) ldo = f;
  with_width(f, [&](auto F) {
    at::parallel_for(0, N, 512, [&](int64_t b, int64_t e) {
      for (int64_t n = b; n < e; ++n) {
        float* o = out + n * ldo;
        for (int64_t c = 0; c < F; ++c) o[c] = 0.0f;
        for (int k = 0; k < T; ++k) {
          const float* src = grid + static_cast<int64_t>(idx[n * T + k]) * F;
          const float wk = w[n * T + k];
#pragma omp simd
          for (int64_t c = 0; c < F; ++c) o[c] += wk * src[c];
        }
      }
    });
  });
}

// grad_g (N,D) = sum_t dw[n,t,:] * <grid[idx[n,t]], pv[n]>.
void key_grad_kernel(const float* grid, const float* pv, const int32_t* idx, const float* dw, int64_t N, int T,
                     int dim, int64_t f, float* grad_g) {
  at::parallel_for(0, N, 512, [&](int64_t b, int64_t e) {
    for (int64_t n = b; n < e; ++n) {
      float acc[3] = {0, 0, 0};
      const float* p = pv + n * f;
      for (int k = 0; k < T; ++k) {
        const float* src = grid + static_cast<int64_t>(idx[n * T + k]) * f;
        float dot = 0.0f;
#pragma omp simd reduction(+ : dot)
        for (int64_t c = 0; c < f; ++c) dot += src[c] * p[c];
        for (int d = 0; d < dim; ++d) acc[d] += dw[(n * T + k) * dim + d] * dot;
      }
      for (int d = 0; d < dim; ++d) grad_g[n * dim + d] = acc[d];
    }
  });
}

torch::Tensor run_splat(const torch::Tensor& v, const torch::Tensor& idx, const torch::Tensor& w, int64_t cells) {
  const int64_t B = v.size(0), N = v.size(1), f = v.size(2);
  const int T = static_cast<int>(idx.size(2));
  torch::Tensor out = torch::zeros({B, cells, f}, v.options());
  for (int64_t b = 0; b < B; ++b)
    splat_kernel(v[b].data_ptr<float>(), idx[b].data_ptr<int32_t>(), w[b].data_ptr<float>(), N, T, f, cells,
                 out[b].data_ptr<float>());
  return out;
}

torch::Tensor run_slice(const torch::Tensor& grid, const torch::Tensor& idx, const torch::Tensor& w) {
  const int64_t B = grid.size(0), f = grid.size(2), N = idx.size(1);
  const int T = static_cast<int>(idx.size(2));
  torch::Tensor out = torch::empty({B, N, f}, grid.options());
  for (int64_t b = 0; b < B; ++b)
    slice_kernel(grid[b].data_ptr<float>(), idx[b].data_ptr<int32_t>(), w[b].data_ptr<float>(), N, T, f,
                 out[b].data_ptr<float>());
  return out;
}

torch::Tensor run_key_grad(const torch::Tensor& grid, const torch::Tensor& pv, const torch::Tensor& idx,
                           const torch::Tensor& dw) {
  const int64_t B = pv.size(0), N = pv.size(1), f = pv.size(2);
  const int T = static_cast<int>(idx.size(2));
  const int dim = static_cast<int>(dw.size(3));
  torch::Tensor out = torch::empty({B, N, dim}, pv.options());
  for (int64_t b = 0; b < B; ++b)
    key_grad_kernel(grid[b].data_ptr<float>(), pv[b].data_ptr<float>(), idx[b].data_ptr<int32_t>(),
                    dw[b].data_ptr<float>(), N, T, dim, f, out[b].data_ptr<float>());
  return out;
}

// Autograd wrappers. Inputs: the differentiable tensor, g, then the taps as
// plain (non-differentiable) tensors.
struct SplatFn : public torch::autograd::Function<SplatFn> {
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& v, const torch::Tensor& g,
                               const torch::Tensor& idx, const torch::Tensor& w, const torch::Tensor& dw,
                               int64_t cells) {
    ctx->save_for_backward({v, idx, w, dw});
    return run_splat(v, idx, w, cells);
  }
  static tensor_list backward(AutogradContext* ctx, tensor_list grads) {
    auto s = ctx->get_saved_variables();
    torch::Tensor gg = grads[0].contiguous();
    torch::Tensor grad_v = run_slice(gg, s[1], s[2]);
    torch::Tensor grad_g;
    if (s[3].defined() && s[3].numel() > 0) grad_g = run_key_grad(gg, s[0], s[1], s[3]);
    return {grad_v, grad_g, torch::Tensor(), torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

struct SliceFn : public torch::autograd::Function<SliceFn> {
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& grid, const torch::Tensor& g,
                               const torch::Tensor& idx, const torch::Tensor& w, const torch::Tensor& dw) {
    ctx->save_for_backward({grid, idx, w, dw});
    return run_slice(grid, idx, w);
  }
  static tensor_list backward(AutogradContext* ctx, tensor_list grads) {
    auto s = ctx->get_saved_variables();
    torch::Tensor go = grads[0].contiguous();
    torch::Tensor grad_grid = run_splat(go, s[1], s[2], s[0].size(1));
    torch::Tensor grad_g;
    if (s[3].defined() && s[3].numel() > 0) grad_g = run_key_grad(s[0], go, s[1], s[3]);
    return {grad_grid, grad_g, torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

// ---------------------------------------------------------------- keys
struct KeysFn : public torch::autograd::Function<KeysFn> {
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& p_in, const torch::Tensor& delta_in,
                               const torch::Tensor& s_in, const torch::Tensor& A_in, const torch::Tensor& b_in,
                               int64_t dim, int64_t G) {
    torch::Tensor p = p_in.contiguous(), delta = delta_in.contiguous();
    torch::Tensor A = A_in.contiguous(), bb = b_in.contiguous();
    const int64_t B = p.size(0), N = p.size(1);
    torch::Tensor g = torch::empty({B, N, dim}, p.options());
    torch::Tensor th = torch::empty({B, N, dim}, p.options());  // tanh(k) for the backward
    const float s = s_in.item<float>();
    const float* a = A.data_ptr<float>();
    const float* bp = bb.data_ptr<float>();
    const float* pp = p.data_ptr<float>();
    const float* dp = delta.data_ptr<float>();
    float* gp = g.data_ptr<float>();
    float* tp = th.data_ptr<float>();
    const float half = 0.5f * static_cast<float>(G - 1);
    at::parallel_for(0, B * N, 2048, [&](int64_t b0, int64_t e0) {
      for (int64_t n = b0; n < e0; ++n) {
        const float q0 = pp[3 * n] + s * dp[3 * n], q1 = pp[3 * n + 1] + s * dp[3 * n + 1],
                    q2 = pp[3 * n + 2] + s * dp[3 * n + 2];
        for (int64_t d = 0; d < dim; ++d) {
          const float k = a[3 * d] * q0 + a[3 * d + 1] * q1 + a[3 * d + 2] * q2 + bp[d];
          const float t = key_tanh(k);
          tp[n * dim + d] = t;
          gp[n * dim + d] = (t + 1.0f) * half;
        }
      }
    });
    ctx->saved_data["dim"] = dim;
    ctx->saved_data["G"] = G;
    ctx->save_for_backward({p, delta, s_in, A, th});
    return g;
  }
  static tensor_list backward(AutogradContext* ctx, tensor_list grads) {
    auto sv = ctx->get_saved_variables();
    torch::Tensor p = sv[0], delta = sv[1], s_t = sv[2], A = sv[3], th = sv[4];
    const int64_t dim = ctx->saved_data["dim"].toInt(), G = ctx->saved_data["G"].toInt();
    // grad_k (B,N,3): zero on axes the head drops.
    torch::Tensor gk = torch::zeros({p.size(0), p.size(1), 3}, p.options());
    gk.narrow(2, 0, dim).copy_(grads[0] * (1 - th * th) * (0.5 * static_cast<double>(G - 1)));
    // Only what is asked for: with a frozen network (the outfit fit) only delta
    // needs a gradient; p is the body, s, A and b are parameters.
    torch::Tensor gA, gb, gs, gp, gd;
    if (ctx->needs_input_grad(3)) {
      torch::Tensor q = p + s_t * delta;
      gA = torch::einsum("bni,bnj->ij", {gk, q});
    }
    if (ctx->needs_input_grad(4)) gb = gk.sum(at::IntArrayRef{0, 1});
    if (ctx->needs_input_grad(0) || ctx->needs_input_grad(1) || ctx->needs_input_grad(2)) {
      torch::Tensor gq = torch::matmul(gk, A);  // A^T grad_k per point
      if (ctx->needs_input_grad(2)) gs = (gq * delta).sum().view({1});
      if (ctx->needs_input_grad(1)) gd = gq * s_t;
      if (ctx->needs_input_grad(0)) gp = gq;
    }
    return {gp, gd, gs, gA, gb, torch::Tensor(), torch::Tensor()};
  }
};

// ---------------------------------------------------------------- AdaIN
constexpr float kNormEps = 1e-5f;

void strided_moments(const float* x, int64_t ld, int64_t N, int64_t C, double* mean, double* var);

struct AdaInFn : public torch::autograd::Function<AdaInFn> {
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& x_in, const torch::Tensor& gamma_in,
                               const torch::Tensor& beta_in, bool relu) {
    torch::Tensor x = x_in.contiguous();
    torch::Tensor gamma = gamma_in.contiguous(), beta = beta_in.contiguous();
    const int64_t B = x.size(0), N = x.size(1), C = x.size(2);
    torch::Tensor y = torch::empty_like(x);
    std::vector<torch::Tensor> stats;  // per batch item (4,C): mean, rstd, scale, shift
    for (int64_t b = 0; b < B; ++b)
      stats.push_back(adain_fwd(x[b].data_ptr<float>(), C, N, C, gamma[b].data_ptr<float>(), beta[b].data_ptr<float>(),
                                relu ? Out::kRelu : Out::kPlain, y[b].data_ptr<float>(), C));
    ctx->saved_data["relu"] = relu;
    ctx->save_for_backward({x, gamma, torch::stack(stats)});
    return y;
  }

  static tensor_list backward(AutogradContext* ctx, tensor_list grads) {
    auto s = ctx->get_saved_variables();
    const bool relu = ctx->saved_data["relu"].toBool();
    torch::Tensor x = s[0], gamma = s[1], stats = s[2];
    torch::Tensor gy = grads[0].contiguous();
    const int64_t B = x.size(0), N = x.size(1), C = x.size(2);
    // The outfit fit differentiates by the code only: x of the stem's AdaIN (body
    // points times a frozen weight) needs no gradient, so that pass is skipped.
    const bool need_x = ctx->needs_input_grad(0);
    const bool need_gamma = ctx->needs_input_grad(1), need_beta = ctx->needs_input_grad(2);
    torch::Tensor gx = need_x ? torch::empty_like(x) : torch::Tensor();
    torch::Tensor ggamma = torch::empty({B, C}, x.options());
    torch::Tensor gbeta = torch::empty({B, C}, x.options());
    for (int64_t b = 0; b < B; ++b)
      adain_bwd(x[b].data_ptr<float>(), C, gy[b].data_ptr<float>(), C, N, C, stats[b], gamma[b].data_ptr<float>(), relu,
                ggamma[b].data_ptr<float>(), gbeta[b].data_ptr<float>(), need_x ? gx[b].data_ptr<float>() : nullptr, C);
    return {gx, need_gamma ? ggamma : torch::Tensor(), need_beta ? gbeta : torch::Tensor(), torch::Tensor()};
  }
};

// Shifted one-pass column moments of a strided (N rows, stride ld) block of C
// columns: float sums of (x - x[0]) over 256-row chunks (the shift by the first
// row keeps the one-pass variance accurate), combined in double across chunks
// and threads.
void strided_moments(const float* x, int64_t ld, int64_t N, int64_t C, double* mean, double* var) {
  if (N <= 0) {  // no rows: zero moments (the shift below reads row 0)
    std::fill(mean, mean + C, 0.0);
    std::fill(var, var + C, 0.0);
    return;
  }
  const int nt = at::get_num_threads();
  std::vector<double> part(static_cast<size_t>(nt) * 2 * C, 0.0);
  std::vector<float> k(x, x + C);
  at::parallel_for(0, N, std::max<int64_t>(256, (N + nt - 1) / nt), [&](int64_t b, int64_t e) {
    std::vector<float> s1(C), s2(C);
    double* dst = part.data() + static_cast<size_t>(at::get_thread_num()) * 2 * C;
    const float* kk = k.data();
    for (int64_t n0 = b; n0 < e; n0 += 256) {
      const int64_t n1 = std::min(e, n0 + 256);
      std::fill(s1.begin(), s1.end(), 0.0f);
      std::fill(s2.begin(), s2.end(), 0.0f);
      for (int64_t n = n0; n < n1; ++n) {
        const float* r = x + n * ld;
#pragma omp simd
        for (int64_t c = 0; c < C; ++c) {
          const float d = r[c] - kk[c];
          s1[c] += d;
          s2[c] += d * d;
        }
      }
      for (int64_t c = 0; c < C; ++c) {
        dst[c] += s1[c];
        dst[C + c] += s2[c];
      }
    }
  });
  for (int64_t c = 0; c < C; ++c) {
    double a = 0, q = 0;
    for (int t = 0; t < nt; ++t) {
      a += part[static_cast<size_t>(t) * 2 * C + c];
      q += part[static_cast<size_t>(t) * 2 * C + C + c];
    }
    const double m = a / static_cast<double>(N);
    mean[c] = k[c] + m;
    var[c] = std::max(0.0, q / static_cast<double>(N) - m * m);
  }
}

// scale/shift of AdaIN from moments: y = x * scale + shift.
void adain_affine(const double* mean, const double* var, const float* gamma, const float* beta, int64_t C, float* scale,
                  float* shift) {
  for (int64_t c = 0; c < C; ++c) {
    const float rstd = static_cast<float>(1.0 / std::sqrt(var[c] + kNormEps));
    scale[c] = rstd * (1.0f + gamma[c]);
    shift[c] = beta[c] - static_cast<float>(mean[c]) * scale[c];
  }
}

constexpr int64_t kChunk = 512;  // rows per partial sum (fixed, so sums do not depend on the thread count)

// AdaIN forward (kernels.h).
torch::Tensor adain_fwd(const float* x, int64_t ldx, int64_t N, int64_t C, const float* gamma, const float* beta,
                        Out mode, float* y, int64_t ldy) {
  std::vector<double> mean(C), var(C);
  strided_moments(x, ldx, N, C, mean.data(), var.data());
  torch::Tensor st = torch::empty({4, C}, torch::kFloat32);
  float* sp = st.data_ptr<float>();
  adain_affine(mean.data(), var.data(), gamma, beta, C, sp + 2 * C, sp + 3 * C);
  for (int64_t c = 0; c < C; ++c) {
    sp[c] = static_cast<float>(mean[c]);
    sp[C + c] = static_cast<float>(1.0 / std::sqrt(var[c] + kNormEps));
  }
  const float* __restrict sc = sp + 2 * C;
  const float* __restrict sh = sp + 3 * C;
  at::parallel_for(0, N, 1024, [&](int64_t n0, int64_t n1) {
    for (int64_t n = n0; n < n1; ++n) {
      const float* __restrict xr = x + n * ldx;
      float* __restrict yr = y + n * ldy;
      if (mode == Out::kRelu) {
#pragma omp simd
        for (int64_t c = 0; c < C; ++c) yr[c] = std::max(xr[c] * sc[c] + sh[c], 0.0f);
      } else if (mode == Out::kAddRelu) {
#pragma omp simd
        for (int64_t c = 0; c < C; ++c) yr[c] += std::max(xr[c] * sc[c] + sh[c], 0.0f);
      } else {
#pragma omp simd
        for (int64_t c = 0; c < C; ++c) yr[c] = xr[c] * sc[c] + sh[c];
      }
    }
  });
  return st;
}

// AdaIN backward (kernels.h), the ReLU mask recomputed from x.
void adain_bwd(const float* x, int64_t ldx, const float* gy, int64_t ldg, int64_t N, int64_t C,
               const torch::Tensor& stats, const float* gamma, bool relu, float* dgamma, float* dbeta, float* gx,
               int64_t ldo) {
  const float* __restrict mean = stats.data_ptr<float>();
  const float* __restrict rstd = mean + C;
  const float* __restrict sc = mean + 2 * C;
  const float* __restrict sh = mean + 3 * C;
  const int64_t chunks = (N + kChunk - 1) / kChunk;
  std::vector<float> part(static_cast<size_t>(chunks) * 2 * C, 0.0f);
  at::parallel_for(0, chunks, 1, [&](int64_t c0, int64_t c1) {
    for (int64_t ch = c0; ch < c1; ++ch) {
      float* __restrict ag = part.data() + static_cast<size_t>(ch) * 2 * C;
      float* __restrict ax = ag + C;
      for (int64_t n = ch * kChunk; n < std::min(N, (ch + 1) * kChunk); ++n) {
        const float* __restrict xr = x + n * ldx;
        const float* __restrict gr = gy + n * ldg;
        if (relu) {
#pragma omp simd
          for (int64_t c = 0; c < C; ++c) {
            const float xv = xr[c], gv = gr[c];
            const float g = xv * sc[c] + sh[c] > 0.0f ? gv : 0.0f;
            ag[c] += g;
            ax[c] += g * (xv - mean[c]) * rstd[c];
          }
        } else {
#pragma omp simd
          for (int64_t c = 0; c < C; ++c) {
            ag[c] += gr[c];
            ax[c] += gr[c] * (xr[c] - mean[c]) * rstd[c];
          }
        }
      }
    }
  });
  std::vector<double> sg(C, 0.0), sgx(C, 0.0);
  for (int64_t ch = 0; ch < chunks; ++ch)
    for (int64_t c = 0; c < C; ++c) {
      sg[c] += part[static_cast<size_t>(ch) * 2 * C + c];
      sgx[c] += part[static_cast<size_t>(ch) * 2 * C + C + c];
    }
  std::vector<float> k1(C), k2(C), k3(C);
  for (int64_t c = 0; c < C; ++c) {
    dgamma[c] = static_cast<float>(sgx[c]);
    dbeta[c] = static_cast<float>(sg[c]);
    k1[c] = rstd[c] * (1.0f + gamma[c]);
    k2[c] = static_cast<float>(sg[c] / N);
    k3[c] = static_cast<float>(sgx[c] / N) * rstd[c];
  }
  if (!gx) return;
  const float* __restrict K1 = k1.data();
  const float* __restrict K2 = k2.data();
  const float* __restrict K3 = k3.data();
  at::parallel_for(0, N, 1024, [&](int64_t n0, int64_t n1) {
    for (int64_t n = n0; n < n1; ++n) {
      const float* __restrict xr = x + n * ldx;
      const float* __restrict gr = gy + n * ldg;
      float* __restrict o = gx + n * ldo;
      if (relu) {
#pragma omp simd
        for (int64_t c = 0; c < C; ++c) {
          const float xv = xr[c], gv = gr[c];
          const float g = xv * sc[c] + sh[c] > 0.0f ? gv : 0.0f;
          o[c] = K1[c] * (g - K2[c] - (xv - mean[c]) * K3[c]);
        }
      } else {
#pragma omp simd
        for (int64_t c = 0; c < C; ++c) o[c] = K1[c] * (gr[c] - K2[c] - (xr[c] - mean[c]) * K3[c]);
      }
    }
  });
}

}  // namespace kernels

using namespace kernels;

torch::Tensor head_splat_infer(const torch::Tensor& kv_in, int64_t off, int64_t f, const torch::Tensor& p_in,
                               const torch::Tensor& delta_b, const torch::Tensor& s_t, const torch::Tensor& A_in,
                               const torch::Tensor& kb_in, int dim, int G, const torch::Tensor& gamma_in,
                               const torch::Tensor& beta_in, Taps& taps) {
  RECORD_FUNCTION("pd::head_splat_infer", std::vector<c10::IValue>());
  torch::Tensor kv = kv_in.contiguous(), p = p_in.contiguous();
  torch::Tensor A = A_in.contiguous(), kb = kb_in.contiguous(), db = delta_b.contiguous();
  torch::Tensor gamma = gamma_in.contiguous(), beta = beta_in.contiguous();
  const int64_t B = kv.size(0), N = kv.size(1), K = kv.size(2);
  const int T = 1 << dim;
  taps.dim = dim;
  taps.grid = G;
  taps.idx = torch::empty({B, N, T}, kv.options().dtype(torch::kInt32));
  taps.w = torch::empty({B, N, T}, kv.options());
  taps.dw = torch::Tensor();
  const int64_t cells = taps.cells();
  torch::Tensor grid = torch::zeros({B, cells, f}, kv.options());
  const float s = s_t.item<float>();
  const float* a = A.data_ptr<float>();
  const float* kbp = kb.data_ptr<float>();
  const float* dbp = db.data_ptr<float>();
  const float half = 0.5f * static_cast<float>(G - 1);
  std::vector<double> mean(f), var(f);
  std::vector<float> scale(f), shift(f);
  for (int64_t b = 0; b < B; ++b) {
    const float* kvp = kv[b].data_ptr<float>();
    const float* pp = p[b].data_ptr<float>();
    int32_t* idx = taps.idx[b].data_ptr<int32_t>();
    float* w = taps.w[b].data_ptr<float>();
    // Pass 1: keys + taps (values statistics run over the same rows next).
    at::parallel_for(0, N, 1024, [&](int64_t n0, int64_t n1) {
      for (int64_t n = n0; n < n1; ++n) {
        const float* r = kvp + n * K + off;
        float q[3], g[3];
        for (int d = 0; d < 3; ++d) q[d] = pp[3 * n + d] + s * (r[d] + dbp[d]);
        for (int d = 0; d < dim; ++d) {
          const float k = a[3 * d] * q[0] + a[3 * d + 1] * q[1] + a[3 * d + 2] * q[2] + kbp[d];
          g[d] = (key_tanh(k) + 1.0f) * half;
        }
        point_taps(g, dim, G, idx + n * T, w + n * T, nullptr);
      }
    });
    strided_moments(kvp + off + 3, K, N, f, mean.data(), var.data());
    adain_affine(mean.data(), var.data(), gamma[b].data_ptr<float>(), beta[b].data_ptr<float>(), f, scale.data(),
                 shift.data());
    // Pass 2: splat the normalised values; the weights of a point sum to 1, so
    // splat(v * scale + shift) = splat(v) * scale + shift * (splatted weight).
    torch::Tensor vals = torch::empty({N, f}, kv.options());
    float* vp = vals.data_ptr<float>();
    const float* sc = scale.data();
    const float* sh = shift.data();
    at::parallel_for(0, N, 1024, [&](int64_t n0, int64_t n1) {
      for (int64_t n = n0; n < n1; ++n) {
        const float* r = kvp + n * K + off + 3;
        float* o = vp + n * f;
#pragma omp simd
        for (int64_t c = 0; c < f; ++c) o[c] = r[c] * sc[c] + sh[c];
      }
    });
    splat_kernel(vp, idx, w, N, T, f, cells, grid[b].data_ptr<float>());
  }
  return grid;
}

void head_slice_infer(const torch::Tensor& grid_in, const Taps& taps, const torch::Tensor& gamma_in,
                      const torch::Tensor& beta_in, torch::Tensor& out, int64_t col) {
  RECORD_FUNCTION("pd::head_slice_infer", std::vector<c10::IValue>());
  torch::Tensor grid = grid_in.contiguous();
  torch::Tensor gamma = gamma_in.contiguous(), beta = beta_in.contiguous();
  const int64_t B = grid.size(0), f = grid.size(2), N = taps.idx.size(1), F = out.size(2);
  const int T = static_cast<int>(taps.idx.size(2));
  std::vector<double> mean(f), var(f);
  std::vector<float> scale(f), shift(f);
  for (int64_t b = 0; b < B; ++b) {
    const float* gp = grid[b].data_ptr<float>();
    const int32_t* idx = taps.idx[b].data_ptr<int32_t>();
    const float* w = taps.w[b].data_ptr<float>();
    float* op = out[b].data_ptr<float>() + col;
    slice_kernel(gp, idx, w, N, T, f, op, F);
    strided_moments(op, F, N, f, mean.data(), var.data());
    adain_affine(mean.data(), var.data(), gamma[b].data_ptr<float>(), beta[b].data_ptr<float>(), f, scale.data(),
                 shift.data());
    const float* sc = scale.data();
    const float* sh = shift.data();
    at::parallel_for(0, N, 1024, [&](int64_t n0, int64_t n1) {
      for (int64_t n = n0; n < n1; ++n) {
        float* o = op + n * F;
#pragma omp simd
        for (int64_t c = 0; c < f; ++c) o[c] = std::max(o[c] * sc[c] + sh[c], 0.0f);
      }
    });
  }
}

void adain_relu_residual_infer(const torch::Tensor& u_in, const torch::Tensor& gamma_in, const torch::Tensor& beta_in,
                               torch::Tensor& x) {
  RECORD_FUNCTION("pd::adain_residual_infer", std::vector<c10::IValue>());
  torch::Tensor u = u_in.contiguous();
  torch::Tensor gamma = gamma_in.contiguous(), beta = beta_in.contiguous();
  const int64_t B = u.size(0), N = u.size(1), C = u.size(2);
  std::vector<double> mean(C), var(C);
  std::vector<float> scale(C), shift(C);
  for (int64_t b = 0; b < B; ++b) {
    const float* up = u[b].data_ptr<float>();
    float* xp = x[b].data_ptr<float>();
    strided_moments(up, C, N, C, mean.data(), var.data());
    adain_affine(mean.data(), var.data(), gamma[b].data_ptr<float>(), beta[b].data_ptr<float>(), C, scale.data(),
                 shift.data());
    const float* sc = scale.data();
    const float* sh = shift.data();
    at::parallel_for(0, N, 512, [&](int64_t n0, int64_t n1) {
      for (int64_t n = n0; n < n1; ++n) {
        const float* r = up + n * C;
        float* o = xp + n * C;
#pragma omp simd
        for (int64_t c = 0; c < C; ++c) o[c] += std::max(r[c] * sc[c] + sh[c], 0.0f);
      }
    });
  }
}

int64_t Taps::cells() const {
  int64_t c = 1;
  for (int d = 0; d < dim; ++d) c *= grid;
  return c;
}

torch::Tensor grid_keys(const torch::Tensor& p, const torch::Tensor& delta, const torch::Tensor& s,
                        const torch::Tensor& A, const torch::Tensor& b, int dim, int grid) {
  RECORD_FUNCTION("pd::keys", std::vector<c10::IValue>());
  check_float3(p, "points", 3);
  check_float3(delta, "key offsets", 3);
  return KeysFn::apply(p, delta, s, A, b, static_cast<int64_t>(dim), static_cast<int64_t>(grid));
}

Taps grid_taps(const torch::Tensor& g_in, int dim, int grid, bool with_derivs) {
  RECORD_FUNCTION("pd::taps", std::vector<c10::IValue>());
  check_float3(g_in, "keys", dim);
  if (dim != 2 && dim != 3) throw_error("grid_taps", "dim must be 2 or 3, got " + std::to_string(dim));
  if (grid < 2) throw_error("grid_taps", "grid size must be >= 2, got " + std::to_string(grid));
  torch::Tensor g = g_in.detach().contiguous();
  const int64_t B = g.size(0), N = g.size(1);
  const int T = 1 << dim;
  Taps t;
  t.dim = dim;
  t.grid = grid;
  t.idx = torch::empty({B, N, T}, g.options().dtype(torch::kInt32));
  t.w = torch::empty({B, N, T}, g.options());
  if (with_derivs) t.dw = torch::empty({B, N, T, dim}, g.options());
  taps_kernel(g.data_ptr<float>(), B * N, dim, grid, t.idx.data_ptr<int32_t>(), t.w.data_ptr<float>(),
              with_derivs ? t.dw.data_ptr<float>() : nullptr);
  return t;
}

torch::Tensor splat(const torch::Tensor& values, const torch::Tensor& g, const Taps& taps) {
  RECORD_FUNCTION("pd::splat", std::vector<c10::IValue>());
  check_float3(values, "values", -1);
  torch::Tensor v = values.contiguous();
  if (!torch::GradMode::is_enabled() || (!v.requires_grad() && !g.requires_grad()))
    return run_splat(v, taps.idx, taps.w, taps.cells());
  torch::Tensor dw = (g.requires_grad() && taps.dw.defined()) ? taps.dw : torch::empty({0}, v.options());
  return SplatFn::apply(v, g, taps.idx, taps.w, dw, taps.cells());
}

torch::Tensor slice(const torch::Tensor& grid, const torch::Tensor& g, const Taps& taps) {
  RECORD_FUNCTION("pd::slice", std::vector<c10::IValue>());
  check_float3(grid, "grid", -1);
  if (grid.size(1) != taps.cells())
    throw_error("drape op slice", "grid has " + std::to_string(grid.size(1)) + " cells, taps expect " +
                                      std::to_string(taps.cells()));
  torch::Tensor gr = grid.contiguous();
  if (!torch::GradMode::is_enabled() || (!gr.requires_grad() && !g.requires_grad()))
    return run_slice(gr, taps.idx, taps.w);
  torch::Tensor dw = (g.requires_grad() && taps.dw.defined()) ? taps.dw : torch::empty({0}, gr.options());
  return SliceFn::apply(gr, g, taps.idx, taps.w, dw);
}

// 3x3x3 convolution (zero padding 1) of a channels-last grid (B, G^3, f) as
// one batched 3x3 conv2d over the depth slices with the three depth taps
// stacked as output channels, then a shifted sum over depth. Batch-1 conv3d
// falls back to a slow im2col path in libtorch 1.13 (12 ms at 16^3 x 16 vs
// ~1 ms here); conv2d on channels-last input runs through oneDNN.
torch::Tensor conv3x3x3_channels_last(const torch::Tensor& grid, const torch::Tensor& w, const torch::Tensor& bias,
                                      int64_t B, int64_t G, int64_t f) {
  RECORD_FUNCTION("pd::conv3d", std::vector<c10::IValue>());
  torch::Tensor slices = grid.view({B * G, G, G, f}).permute({0, 3, 1, 2});  // (B*D, f, H, W) channels-last
  torch::Tensor w2 = w.permute({2, 0, 1, 3, 4}).reshape({3 * f, f, 3, 3}).contiguous(at::MemoryFormat::ChannelsLast);
  torch::Tensor y = torch::conv2d(slices, w2, {}, 1, 1);                       // (B*D, 3f, H, W)
  y = y.permute({0, 2, 3, 1}).reshape({B, G, G * G, 3, f});                    // depth tap k at [..., k, :]
  torch::Tensor out = y.select(3, 1).clone(at::MemoryFormat::Contiguous);  // (B, D, H*W, f)
  out.narrow(1, 1, G - 1).add_(y.select(3, 0).narrow(1, 0, G - 1));
  out.narrow(1, 0, G - 1).add_(y.select(3, 2).narrow(1, 1, G - 1));
  if (bias.defined()) out = out + bias;
  return out.view({B, G * G * G, f});
}

torch::Tensor adain(const torch::Tensor& x, const torch::Tensor& gamma, const torch::Tensor& beta, bool relu) {
  RECORD_FUNCTION("pd::adain", std::vector<c10::IValue>());
  check_float3(x, "x", -1);
  if (gamma.dim() != 2 || beta.dim() != 2 || gamma.size(0) != x.size(0) || gamma.size(1) != x.size(2) ||
      beta.sizes() != gamma.sizes())
    throw_error("drape op adain", "gamma/beta must be (B,C) matching x (B,N,C)");
  return AdaInFn::apply(x, gamma, beta, relu);
}

}  // namespace pd::drape_ops

#if PD_DRAPE_KERNELS_AVX2
#pragma GCC pop_options
#endif
