// Fused draping-network operators against plain libtorch formulations and
// finite differences.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/drape/ops.h"

namespace {

using namespace pd::drape_ops;

// Keys in grid coordinates, kept away from cell borders so finite differences
// do not cross a kink of the piecewise-linear weights.
torch::Tensor random_keys(int64_t B, int64_t N, int dim, int G) {
  torch::Tensor cell = torch::randint(0, G - 1, {B, N, dim}).to(torch::kFloat32);
  return cell + 0.1 + 0.8 * torch::rand({B, N, dim});
}

TEST(DrapeOps, SliceMatchesGridSample2D) {
  torch::manual_seed(1);
  const int G = 9, f = 5;
  torch::Tensor g = random_keys(2, 300, 2, G);
  torch::Tensor grid = torch::randn({2, G * G, f});
  Taps t = grid_taps(g, 2, G, false);
  torch::Tensor out = slice(grid, g, t);
  torch::Tensor img = grid.view({2, G, G, f}).permute({0, 3, 1, 2});
  // grid_sample: last coordinate is x (width) = our axis 1.
  torch::Tensor coords = (g.flip(-1) / (G - 1) * 2 - 1).unsqueeze(1);  // (B,1,N,2)
  torch::Tensor ref = torch::grid_sampler(img, coords, 0, 0, true).squeeze(2).permute({0, 2, 1});
  EXPECT_LT((out - ref).abs().max().item<float>(), 1e-5);
}

TEST(DrapeOps, SliceMatchesGridSample3D) {
  torch::manual_seed(2);
  const int G = 6, f = 4;
  torch::Tensor g = random_keys(1, 200, 3, G);
  torch::Tensor grid = torch::randn({1, G * G * G, f});
  Taps t = grid_taps(g, 3, G, false);
  torch::Tensor out = slice(grid, g, t);
  torch::Tensor vol = grid.view({1, G, G, G, f}).permute({0, 4, 1, 2, 3});
  torch::Tensor coords = (g.flip(-1) / (G - 1) * 2 - 1).view({1, 1, 1, 200, 3});
  torch::Tensor ref = torch::grid_sampler(vol, coords, 0, 0, true).view({1, f, 200}).permute({0, 2, 1});
  EXPECT_LT((out - ref).abs().max().item<float>(), 1e-5);
}

TEST(DrapeOps, SplatIsAdjointOfSliceAndConservesMass) {
  torch::manual_seed(3);
  for (int dim : {2, 3}) {
    const int G = 7, f = 6;
    // Enough points to take the multi-threaded path of the splat.
    torch::Tensor g = random_keys(2, 5000, dim, G);
    Taps t = grid_taps(g, dim, G, false);
    torch::Tensor v = torch::randn({2, 5000, f});
    torch::Tensor grid = torch::randn({2, t.cells(), f});
    torch::Tensor s = splat(v, g, t);
    ASSERT_EQ(s.size(1), t.cells());
    const double lhs = (s * grid).sum().item<double>();
    const double rhs = (v * slice(grid, g, t)).sum().item<double>();
    EXPECT_NEAR(lhs, rhs, 1e-3 * std::abs(lhs) + 1e-3) << "dim " << dim;
    // Bilinear weights sum to one: total mass per channel is preserved.
    EXPECT_LT((s.sum(1) - v.sum(1)).abs().max().item<float>(), 1e-2);
  }
}

// Central finite differences of a scalar function of one tensor.
torch::Tensor numeric_grad(const std::function<double(const torch::Tensor&)>& fn, torch::Tensor x, double h) {
  torch::Tensor gr = torch::zeros_like(x);
  auto xa = x.view(-1);
  auto ga = gr.view(-1);
  for (int64_t i = 0; i < xa.numel(); ++i) {
    float old = xa[i].item<float>();
    xa[i] = old + h;
    double fp = fn(x);
    xa[i] = old - h;
    double fm = fn(x);
    xa[i] = old;
    ga[i] = (fp - fm) / (2 * h);
  }
  return gr;
}

TEST(DrapeOps, SplatAndSliceGradientsMatchFiniteDifferences) {
  torch::manual_seed(4);
  for (int dim : {2, 3}) {
    const int G = 5, f = 3, N = 12;
    torch::Tensor g0 = random_keys(1, N, dim, G);
    torch::Tensor v0 = torch::randn({1, N, f});
    const int64_t cells = dim == 2 ? G * G : G * G * G;
    torch::Tensor R = torch::randn({1, cells, f});
    torch::Tensor grid0 = torch::randn({1, cells, f});
    torch::Tensor S = torch::randn({1, N, f});
    // L1 = <splat(v, g), R>, L2 = <slice(grid, g), S>
    auto l1 = [&](const torch::Tensor& v, const torch::Tensor& g) {
      Taps t = grid_taps(g, dim, G, true);
      return (splat(v, g, t) * R).sum();
    };
    auto l2 = [&](const torch::Tensor& grid, const torch::Tensor& g) {
      Taps t = grid_taps(g, dim, G, true);
      return (slice(grid, g, t) * S).sum();
    };
    torch::Tensor v = v0.clone().requires_grad_(true), g = g0.clone().requires_grad_(true);
    l1(v, g).backward();
    torch::NoGradGuard ng;
    torch::Tensor nv = numeric_grad([&](const torch::Tensor& x) { return l1(x, g0).item<double>(); }, v0.clone(), 1e-2);
    torch::Tensor ngk = numeric_grad([&](const torch::Tensor& x) { return l1(v0, x).item<double>(); }, g0.clone(), 1e-2);
    EXPECT_LT((v.grad() - nv).abs().max().item<float>(), 2e-2) << "splat values, dim " << dim;
    EXPECT_LT((g.grad() - ngk).abs().max().item<float>(), 2e-2) << "splat keys, dim " << dim;
    {
      torch::AutoGradMode on(true);
      torch::Tensor gr = grid0.clone().requires_grad_(true), k = g0.clone().requires_grad_(true);
      l2(gr, k).backward();
      torch::NoGradGuard ng2;
      torch::Tensor ngr = numeric_grad([&](const torch::Tensor& x) { return l2(x, g0).item<double>(); }, grid0.clone(), 1e-2);
      torch::Tensor ngk2 = numeric_grad([&](const torch::Tensor& x) { return l2(grid0, x).item<double>(); }, g0.clone(), 1e-2);
      EXPECT_LT((gr.grad() - ngr).abs().max().item<float>(), 2e-2) << "slice grid, dim " << dim;
      EXPECT_LT((k.grad() - ngk2).abs().max().item<float>(), 2e-2) << "slice keys, dim " << dim;
    }
  }
}

torch::Tensor adain_reference(const torch::Tensor& x, const torch::Tensor& gamma, const torch::Tensor& beta, bool relu) {
  torch::Tensor mean = x.mean(1, true);
  torch::Tensor var = (x - mean).pow(2).mean(1, true);
  torch::Tensor y = (x - mean) / torch::sqrt(var + 1e-5) * (1 + gamma.unsqueeze(1)) + beta.unsqueeze(1);
  return relu ? torch::relu(y) : y;
}

TEST(DrapeOps, AdaInMatchesReferenceForwardAndBackward) {
  torch::manual_seed(5);
  for (bool relu : {false, true}) {
    torch::Tensor x0 = torch::randn({2, 3000, 19}) * 3 + 1.5;
    torch::Tensor ga0 = torch::randn({2, 19}) * 0.3, be0 = torch::randn({2, 19}) * 0.3;
    torch::Tensor W = torch::randn({2, 3000, 19});
    torch::Tensor x = x0.clone().requires_grad_(true), ga = ga0.clone().requires_grad_(true),
                  be = be0.clone().requires_grad_(true);
    torch::Tensor y = adain(x, ga, be, relu);
    (y * W).sum().backward();
    torch::Tensor xr = x0.clone().requires_grad_(true), gr = ga0.clone().requires_grad_(true),
                  br = be0.clone().requires_grad_(true);
    torch::Tensor yr = adain_reference(xr, gr, br, relu);
    (yr * W).sum().backward();
    EXPECT_LT((y - yr).abs().max().item<float>(), 1e-4);
    EXPECT_LT((x.grad() - xr.grad()).abs().max().item<float>(), 1e-3);
    EXPECT_LT((ga.grad() - gr.grad()).abs().max().item<float>(), 1e-2);
    EXPECT_LT((be.grad() - br.grad()).abs().max().item<float>(), 1e-2);
  }
}

TEST(DrapeOps, BadArgumentsAreClearErrors) {
  torch::Tensor g = torch::rand({1, 10, 2});
  EXPECT_THROW(grid_taps(g, 3, 8, false), std::exception);
  EXPECT_THROW(grid_taps(g, 2, 1, false), std::exception);
  Taps t = grid_taps(g, 2, 8, false);
  EXPECT_THROW(slice(torch::zeros({1, 10, 4}), g, t), std::exception);
  EXPECT_THROW(adain(torch::zeros({1, 10, 4}), torch::zeros({1, 3}), torch::zeros({1, 3}), false), std::exception);
}

}  // namespace

namespace {
TEST(DrapeOps, Conv3dBySlicesMatchesConv3d) {
  torch::manual_seed(6);
  const int64_t B = 2, G = 6, f = 5;
  torch::Tensor grid = torch::randn({B, G * G * G, f}).requires_grad_(true);
  torch::Tensor w = torch::randn({f, f, 3, 3, 3}), b = torch::randn({f});
  torch::Tensor out = pd::drape_ops::conv3x3x3_channels_last(grid, w, b, B, G, f);
  torch::Tensor vol = grid.view({B, G, G, G, f}).permute({0, 4, 1, 2, 3}).contiguous();
  torch::Tensor ref = torch::conv3d(vol, w, b, 1, 1).permute({0, 2, 3, 4, 1}).reshape({B, G * G * G, f});
  EXPECT_LT((out - ref).abs().max().item<float>(), 1e-4);
  torch::Tensor R = torch::randn_like(out);
  torch::Tensor g1 = torch::autograd::grad({(out * R).sum()}, {grid})[0];
  torch::Tensor g2 = torch::autograd::grad({(ref * R).sum()}, {grid})[0];
  EXPECT_LT((g1 - g2).abs().max().item<float>(), 1e-4);
}
}  // namespace

namespace {
TEST(DrapeOps, GridKeysMatchReferenceAndGradients) {
  torch::manual_seed(7);
  for (int dim : {2, 3}) {
    const int G = 11;
    torch::Tensor p = torch::randn({2, 50, 3}).requires_grad_(true);
    torch::Tensor kv = torch::randn({2, 50, 7}).requires_grad_(true);
    torch::Tensor delta = kv.narrow(2, 2, 3);  // a strided view, as in the network
    torch::Tensor s = torch::tensor({0.3f}).requires_grad_(true);
    torch::Tensor A = (torch::eye(3) + 0.2 * torch::randn({3, 3})).requires_grad_(true);
    torch::Tensor b = torch::randn({3}).requires_grad_(true);
    torch::Tensor g = pd::drape_ops::grid_keys(p, delta, s, A, b, dim, G);
    torch::Tensor k = torch::matmul(p + s * delta, A.t()) + b;
    torch::Tensor ref = ((torch::tanh(k) + 1) * (0.5 * (G - 1))).narrow(2, 0, dim);
    EXPECT_LT((g - ref).abs().max().item<float>(), 1e-4);
    torch::Tensor R = torch::randn_like(g);
    auto g1 = torch::autograd::grad({(g * R).sum()}, {p, kv, s, A, b});
    auto g2 = torch::autograd::grad({(ref * R).sum()}, {p, kv, s, A, b});
    for (size_t i = 0; i < g1.size(); ++i)
      EXPECT_LT((g1[i] - g2[i]).abs().max().item<float>(), 1e-3) << "input " << i << " dim " << dim;
  }
}
}  // namespace

// The kernels' CPU requirement: a DrapeNet on a CPU without it is a clear error, not SIGILL.
TEST(DrapeOps, KernelIsaProblemNamesWhatTheCpuLacks) {
  using pd::drape_ops::kernel_isa_problem;
  EXPECT_EQ(kernel_isa_problem(true, true), "");
#if PD_DRAPE_KERNELS_AVX2
  const std::string no_avx2 = kernel_isa_problem(false, true), no_fma = kernel_isa_problem(true, false);
  EXPECT_NE(no_avx2.find("lacks AVX2,"), std::string::npos) << no_avx2;
  EXPECT_NE(no_fma.find("lacks FMA,"), std::string::npos) << no_fma;
  EXPECT_NE(kernel_isa_problem(false, false).find("lacks AVX2 and FMA"), std::string::npos);
  EXPECT_EQ(kernel_isa_problem(), "");  // the machine running the tests runs the kernels too
#else
  EXPECT_EQ(kernel_isa_problem(false, false), "");
#endif
}
