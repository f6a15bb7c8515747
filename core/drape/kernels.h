// Raw-pointer CPU kernels shared by the draping network's fused operators
// (ops.cpp) and its fused code-gradient path (network_code_grad.cpp). Each runs
// its loop with at::parallel_for, so inside a parallel region it runs serially.
// Layout as in ops.h: point-major rows, channels-last grids.
#pragma once
#include <cstdint>

namespace pd::drape_ops::kernels {

// Bilinear (dim 2) / trilinear (dim 3) taps of one point at grid coordinates
// g[0..dim): cell indices, weights and (when dw) d weight / d g (2^dim x dim).
void point_taps(const float* g, int dim, int G, int32_t* idx, float* w, float* dw);

// out (cells,f) += sum_n sum_t w[n,t] v[n,:] at idx[n,t] (one batch item).
void splat_kernel(const float* v, const int32_t* idx, const float* w, int64_t N, int T, int64_t f, int64_t cells,
                  float* out);
// out (N,f) = sum_t w[n,t] grid[idx[n,t],:].
void slice_kernel(const float* grid, const int32_t* idx, const float* w, int64_t N, int T, int64_t f, float* out);
// grad_g (N,dim) = sum_t dw[n,t,:] * <grid[idx[n,t]], pv[n]>.
void key_grad_kernel(const float* grid, const float* pv, const int32_t* idx, const float* dw, int64_t N, int T,
                     int dim, int64_t f, float* grad_g);

// Column mean and biased variance of N rows (row stride ld) of C columns.
void strided_moments(const float* x, int64_t ld, int64_t N, int64_t C, double* mean, double* var);
// AdaIN as y = x * scale + shift from the moments (instance norm eps 1e-5).
void adain_affine(const double* mean, const double* var, const float* gamma, const float* beta, int64_t C, float* scale,
                  float* shift);

}  // namespace pd::drape_ops::kernels
