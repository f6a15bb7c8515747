// Raw-pointer CPU kernels shared by the draping network's fused operators
// (ops.cpp) and its fused code-gradient path (network_code_grad.cpp). Each runs
// its loop with at::parallel_for, so inside a parallel region it runs serially.
// Layout as in ops.h: point-major rows, channels-last grids.
#pragma once
#include <torch/types.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace pd::drape_ops::kernels {

// tanh for the keys, 5-6x cheaper than the C library's: 1 - 2 / (e^{2|x|} + 1) with
// e^y = 2^n e^f (|f| <= ln2 / 2, Taylor to f^6: relative error < 1.5e-7), sign restored.
// Absolute error < 3e-7 over the whole line (tests compare the keys with torch::tanh).
inline float key_tanh(float x) {
  const float ax = std::fabs(x) < 9.0f ? std::fabs(x) : 9.0f;  // tanh(9) = 1 to float precision
  const float y = 2.0f * ax * 1.44269504088896341f;             // 2|x| log2(e), in [0, 26]
  const float n = std::floor(y + 0.5f);
  const float f = (y - n) * 0.693147180559945309f;
  const float ef = 1.0f + f * (1.0f + f * (0.5f + f * (1.0f / 6 + f * (1.0f / 24 + f * (1.0f / 120 + f * (1.0f / 720))))));
  const int32_t bits = (static_cast<int32_t>(n) + 127) << 23;  // 2^n
  float two_n;
  std::memcpy(&two_n, &bits, sizeof two_n);
  const float t = 1.0f - 2.0f / (ef * two_n + 1.0f);
  return x < 0.0f ? -t : t;
}

// Calls fn(F) with the feature width f as a compile-time constant for the widths the shipped
// configs use (16 and 32: the per-tap loops then unroll into whole vector operations, no
// remainder handling), else as the run-time value.
template <class Fn>
inline void with_width(int64_t f, Fn&& fn) {
  if (f == 16)
    fn(std::integral_constant<int64_t, 16>{});
  else if (f == 32)
    fn(std::integral_constant<int64_t, 32>{});
  else
    fn(f);
}

// Bilinear (dim 2) / trilinear (dim 3) taps of one point at grid coordinates
// g[0..dim): cell indices and weights of the 2^dim corners (coordinates clamped to the grid),
// and with `dw` the weights' derivatives by each coordinate (2^dim x dim). Inline, with the
// dimension a compile-time constant for 2 and 3 (the loops unroll: it runs once per point
// and head).
template <class Dim>
inline void point_taps_of(const float* g, Dim dim, int G, int32_t* idx, float* w, float* dw) {
  const int T = 1 << dim;
  int i0[3];
  float t[3];
  for (int d = 0; d < dim; ++d) {
    const float x = std::min(std::max(g[d], 0.0f), static_cast<float>(G - 1));
    int i = static_cast<int>(x);
    if (i > G - 2) i = G - 2;
    i0[d] = i;
    t[d] = x - static_cast<float>(i);
  }
  for (int k = 0; k < T; ++k) {
    int cell = 0;
    float wk = 1.0f;
    for (int d = 0; d < dim; ++d) {
      const int bit = (k >> d) & 1;
      cell = cell * G + i0[d] + bit;
      wk *= bit ? t[d] : 1.0f - t[d];
    }
    idx[k] = cell;
    w[k] = wk;
    if (dw) {
      for (int d = 0; d < dim; ++d) {
        float p = 1.0f;
        for (int e2 = 0; e2 < dim; ++e2) {
          if (e2 == d) continue;
          p *= ((k >> e2) & 1) ? t[e2] : 1.0f - t[e2];
        }
        dw[k * dim + d] = ((k >> d) & 1) ? p : -p;
      }
    }
  }
}
inline void point_taps(const float* g, int dim, int G, int32_t* idx, float* w, float* dw) {
  if (dim == 2)
    point_taps_of(g, std::integral_constant<int, 2>{}, G, idx, w, dw);
  else
    point_taps_of(g, std::integral_constant<int, 3>{}, G, idx, w, dw);
}

// out (cells,f) += sum_n sum_t w[n,t] v[n,:] at idx[n,t] (one batch item).
void splat_kernel(const float* v, const int32_t* idx, const float* w, int64_t N, int T, int64_t f, int64_t cells,
                  float* out);
// out (N,f) = sum_t w[n,t] grid[idx[n,t],:].
// Output rows have stride ldo (0 = f: a dense (N,f) out).
void slice_kernel(const float* grid, const int32_t* idx, const float* w, int64_t N, int T, int64_t f, float* out,
                  int64_t ldo = 0);
// grad_g (N,dim) = sum_t dw[n,t,:] * <grid[idx[n,t]], pv[n]>.
void key_grad_kernel(const float* grid, const float* pv, const int32_t* idx, const float* dw, int64_t N, int T,
                     int dim, int64_t f, float* grad_g);

// Fused backward passes of slice / splat: splat v into out (as splat_kernel) or slice grid
// into out (as slice_kernel), and grad_g as key_grad_kernel against `other` / pv, in one pass.
void splat_key_grad_kernel(const float* v, const float* other, const int32_t* idx, const float* w, const float* dw,
                           int64_t N, int T, int dim, int64_t f, int64_t cells, float* out, float* grad_g);
void slice_key_grad_kernel(const float* grid, const float* pv, const int32_t* idx, const float* w, const float* dw,
                           int64_t N, int T, int dim, int64_t f, float* out, float* grad_g);

// Column mean and biased variance of N rows (row stride ld) of C columns.
void strided_moments(const float* x, int64_t ld, int64_t N, int64_t C, double* mean, double* var);
// AdaIN as y = x * scale + shift from the moments (instance norm eps 1e-5).
void adain_affine(const double* mean, const double* var, const float* gamma, const float* beta, int64_t C, float* scale,
                  float* shift);

enum class Out { kPlain, kRelu, kAddRelu };  // y = a, y = relu(a), y += relu(a)

// AdaIN forward over N rows of C columns (row strides ldx, ldy), a = x scale + shift.
// Returns (4,C) float32 = mean, rstd, scale, shift: the backward recomputes the
// ReLU mask from x (a > 0) instead of reading the output back.
torch::Tensor adain_fwd(const float* x, int64_t ldx, int64_t N, int64_t C, const float* gamma, const float* beta,
                        Out mode, float* y, int64_t ldy);

// AdaIN backward of adain_fwd (relu: the kRelu / kAddRelu modes): dgamma = sum g xhat,
// dbeta = sum g, and when gx is not null gx = rstd (1 + gamma) (g - dbeta/N - xhat dgamma/N)
// (row stride ldo), g = gy masked by the ReLU. Sums are taken over fixed 512-row chunks.
void adain_bwd(const float* x, int64_t ldx, const float* gy, int64_t ldg, int64_t N, int64_t C,
               const torch::Tensor& stats, const float* gamma, bool relu, float* dgamma, float* dbeta, float* gx,
               int64_t ldo);

}  // namespace pd::drape_ops::kernels
