// Fused CPU operators of the draping network, each a custom autograd function
// with a hand-written backward (tests/core/drape/test_ops.cpp checks them
// against finite differences and against plain libtorch formulations).
//
// Layout: point features are point-major (B,N,C) float32, contiguous; grids are
// channels-last (B,cells,f) with cells = G^D, cell = (i0*G + i1)*G + i2 for a key
// (g0,g1,g2) in grid coordinates (0..G-1 per axis). A grid tensor viewed as
// (B,G,G,[G,]f) and permuted is a channels-last NCHW / NCDHW tensor for conv.
#pragma once
#include <string>
#include <torch/types.h>

namespace pd::drape_ops {

// Keys in grid coordinates of one head: q = p + s * delta, k = A q + b,
// g_d = (tanh(k_d) + 1) (G - 1) / 2 for the first D axes. p, delta (B,N,3)
// (delta may be a strided view), s (1), A (3,3), b (3) -> g (B,N,D).
// Differentiable in p, delta, s, A and b.
torch::Tensor grid_keys(const torch::Tensor& p, const torch::Tensor& delta, const torch::Tensor& s,
                        const torch::Tensor& A, const torch::Tensor& b, int dim, int grid);

// Bilinear (D=2) / trilinear (D=3) taps of keys g (B,N,D) in grid coordinates:
// idx (B,N,T) int32 cell index, w (B,N,T) weights, dw (B,N,T,D) d w / d g
// (undefined unless with_derivs), T = 2^D. Keys are clamped to [0, G-1].
struct Taps {
  torch::Tensor idx, w, dw;
  int dim = 2;
  int grid = 2;
  int64_t cells() const;
};
Taps grid_taps(const torch::Tensor& g, int dim, int grid, bool with_derivs);

// Splat values (B,N,f) into a (B,cells,f) grid with the taps' weights
// (scatter-add). Differentiable in values and g (through taps.dw).
torch::Tensor splat(const torch::Tensor& values, const torch::Tensor& g, const Taps& taps);

// Slice a (B,cells,f) grid back at the same taps: (B,N,f). Differentiable in
// grid and g. It is the adjoint of splat (a gather of the splat's taps).
torch::Tensor slice(const torch::Tensor& grid, const torch::Tensor& g, const Taps& taps);

// 3x3x3 convolution, zero padding 1, of a channels-last grid (B, G^3, f) with a
// conv3d weight (f,f,3,3,3) and bias (f): (B, G^3, f). Differentiable (libtorch ops).
torch::Tensor conv3x3x3_channels_last(const torch::Tensor& grid, const torch::Tensor& w, const torch::Tensor& bias,
                                      int64_t B, int64_t G, int64_t f);

// AdaIN over points: y = InstanceNorm_N(x) * (1 + gamma) + beta, then ReLU when
// `relu`. x (B,N,C), gamma and beta (B,C). Instance norm eps 1e-5, biased variance.
torch::Tensor adain(const torch::Tensor& x, const torch::Tensor& gamma, const torch::Tensor& beta, bool relu);

// ---- Inference-only fused kernels (no autograd; the network uses them when
// grad mode is off and checks them against the differentiable path in tests).

// One head's first half: keys from p and kv[..., off:off+3] (+ delta_b), taps,
// AdaIN statistics of the values kv[..., off+3:off+3+f], and the splat of the
// normalised values - in two passes over the points. Returns the (B,cells,f) grid
// and the taps (for head_slice_infer).
torch::Tensor head_splat_infer(const torch::Tensor& kv, int64_t off, int64_t f, const torch::Tensor& p,
                               const torch::Tensor& delta_b, const torch::Tensor& s, const torch::Tensor& A,
                               const torch::Tensor& kb, int dim, int grid, const torch::Tensor& gamma,
                               const torch::Tensor& beta, Taps& taps);

// One head's second half: slice the convolved grid at the taps, AdaIN + ReLU,
// written into columns [col, col+f) of out (B,N,F).
void head_slice_infer(const torch::Tensor& grid, const Taps& taps, const torch::Tensor& gamma,
                      const torch::Tensor& beta, torch::Tensor& out, int64_t col);

// x += ReLU(AdaIN(u)) in place (the block's union + residual). x, u (B,N,C).
void adain_relu_residual_infer(const torch::Tensor& u, const torch::Tensor& gamma, const torch::Tensor& beta,
                               torch::Tensor& x);

// The CPU features the kernels of ops.cpp are built for (PD_DRAPE_KERNELS_AVX2: AVX2 and FMA on
// x86-64 with GCC/Clang). Empty when this CPU has them (or nothing is required), else what it
// lacks, for a pd::Error before any kernel runs. `has_avx2` / `has_fma` default to this CPU's.
std::string kernel_isa_problem();
std::string kernel_isa_problem(bool has_avx2, bool has_fma);

}  // namespace pd::drape_ops
