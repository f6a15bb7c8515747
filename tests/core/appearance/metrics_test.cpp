// Image metrics and losses of the appearance: SSIM / MS-SSIM against closed forms and an
// independent per-window loop, PSNR, Dice, the scoring crop.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <vector>

#include "core/appearance/metrics.h"
#include "core/util/error.h"
#include "tests/core/appearance/appearance_test_util.h"

namespace {

// Per channel (B,C flattened), the mean SSIM and the mean contrast-structure term over
// every valid 11x11 window, by a plain double loop with the 2D Gaussian w(u,v) = g(u) g(v).
struct NaiveSsim {
  std::vector<double> ssim, cs;  // B*C
};

NaiveSsim naive_ssim(const torch::Tensor& a_, const torch::Tensor& b_) {
  torch::Tensor a = a_.to(torch::kFloat64).contiguous(), b = b_.to(torch::kFloat64).contiguous();
  const int64_t B = a.size(0), C = a.size(1), H = a.size(2), W = a.size(3);
  double g[11], gs = 0;
  for (int i = 0; i < 11; ++i) gs += g[i] = std::exp(-double((i - 5) * (i - 5)) / (2 * 1.5 * 1.5));
  for (double& v : g) v /= gs;
  const double C1 = 1e-4, C2 = 9e-4;
  auto A = a.accessor<double, 4>(), Bt = b.accessor<double, 4>();
  NaiveSsim r;
  for (int64_t n = 0; n < B; ++n)
    for (int64_t c = 0; c < C; ++c) {
      double sum_s = 0, sum_cs = 0;
      int64_t count = 0;
      for (int64_t y = 0; y + 11 <= H; ++y)
        for (int64_t x = 0; x + 11 <= W; ++x) {
          double ma = 0, mb = 0, saa = 0, sbb = 0, sab = 0;
          for (int v = 0; v < 11; ++v)
            for (int u = 0; u < 11; ++u) {
              const double w = g[v] * g[u], pa = A[n][c][y + v][x + u], pb = Bt[n][c][y + v][x + u];
              ma += w * pa;
              mb += w * pb;
              saa += w * pa * pa;
              sbb += w * pb * pb;
              sab += w * pa * pb;
            }
          const double va = saa - ma * ma, vb = sbb - mb * mb, cov = sab - ma * mb;
          const double cs = (2 * cov + C2) / (va + vb + C2);
          sum_cs += cs;
          sum_s += cs * (2 * ma * mb + C1) / (ma * ma + mb * mb + C1);
          ++count;
        }
      r.ssim.push_back(sum_s / count);
      r.cs.push_back(sum_cs / count);
    }
  return r;
}

// A structured test image (B,C,H,W): smooth waves plus a little uniform noise.
torch::Tensor test_image(int64_t B, int64_t C, int64_t H, int64_t W, uint64_t seed) {
  torch::manual_seed(seed);
  torch::Tensor y = torch::arange(H, torch::kFloat32).view({1, 1, H, 1});
  torch::Tensor x = torch::arange(W, torch::kFloat32).view({1, 1, 1, W});
  torch::Tensor phase = torch::rand({B, C, 1, 1}) * 6.28f;
  torch::Tensor img = 0.5f + 0.25f * torch::sin(x * 0.31f + phase) * torch::cos(y * 0.23f - phase);
  return (img + 0.2f * torch::rand({B, C, H, W})).clamp(0, 1);
}

torch::Tensor noisy(const torch::Tensor& img, double sigma, uint64_t seed) {
  torch::manual_seed(seed);
  return (img + sigma * torch::randn_like(img)).clamp(0, 1);
}

TEST(Metrics, IdenticalImagesScoreOneAndPsnrIsCapped) {
  torch::Tensor a = test_image(2, 3, 176, 180, 1);
  torch::Tensor s = pd::ssim(a, a), ms = pd::ms_ssim(a, a), p = pd::psnr(a, a);
  ASSERT_EQ(s.sizes(), torch::IntArrayRef({2}));
  ASSERT_EQ(ms.sizes(), torch::IntArrayRef({2}));
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(s[i].item<double>(), 1.0, 1e-5);
    EXPECT_NEAR(ms[i].item<double>(), 1.0, 1e-5);
    EXPECT_DOUBLE_EQ(p[i].item<double>(), 100.0);  // the documented cap, not +inf
  }
}

TEST(Metrics, ConstantImagesGiveTheLuminanceTermOnly) {
  const double c1 = 0.3, c2 = 0.7;
  torch::Tensor a = torch::full({1, 3, 16, 20}, c1), b = torch::full({1, 3, 16, 20}, c2);
  const double expected = (2 * c1 * c2 + 1e-4) / (c1 * c1 + c2 * c2 + 1e-4);
  EXPECT_NEAR(pd::ssim(a, b).item<double>(), expected, 1e-4);
  // PSNR of a uniform difference d: -10 log10(d^2).
  EXPECT_NEAR(pd::psnr(a, b).item<double>(), -10 * std::log10(0.4 * 0.4), 1e-4);
}

TEST(Metrics, SsimMatchesAPerWindowDoubleLoop) {
  torch::Tensor a = test_image(2, 3, 19, 23, 2), b = noisy(a, 0.1, 3);
  const NaiveSsim ref = naive_ssim(a, b);
  torch::Tensor s = pd::ssim(a, b);
  for (int n = 0; n < 2; ++n) {
    const double mean = (ref.ssim[n * 3] + ref.ssim[n * 3 + 1] + ref.ssim[n * 3 + 2]) / 3;
    EXPECT_NEAR(s[n].item<double>(), mean, 1e-4);
  }
  EXPECT_LT(s[0].item<double>(), 0.99);  // the noise is visible: not a trivial agreement at 1
}

TEST(Metrics, MsSsimMatchesTheLoopWithRenormalisedWeights) {
  torch::Tensor a = test_image(1, 2, 24, 26, 4), b = noisy(a, 0.08, 5);
  // Two scales: cs at full size ^ w0', SSIM of the 2x2-pooled images ^ w1', w' = w / (w0 + w1).
  const NaiveSsim fine = naive_ssim(a, b);
  const NaiveSsim coarse = naive_ssim(torch::avg_pool2d(a, 2, 2), torch::avg_pool2d(b, 2, 2));
  const double w0 = 0.0448 / (0.0448 + 0.2856), w1 = 0.2856 / (0.0448 + 0.2856);
  double expected = 0;
  for (int c = 0; c < 2; ++c) expected += std::pow(fine.cs[c], w0) * std::pow(coarse.ssim[c], w1) / 2;
  EXPECT_NEAR(pd::ms_ssim(a, b, 2).item<double>(), expected, 1e-4);
  // One scale is plain SSIM.
  EXPECT_NEAR(pd::ms_ssim(a, b, 1).item<double>(), pd::ssim(a, b).item<double>(), 1e-6);
}

TEST(Metrics, ScoresFallWithTheNoiseLevel) {
  torch::Tensor a = test_image(1, 3, 176, 176, 6);
  double last_s = 2, last_ms = 2, last_p = 1e9;
  for (double sigma : {0.02, 0.05, 0.1, 0.2}) {
    torch::Tensor b = noisy(a, sigma, 7);
    const double s = pd::ssim(a, b).item<double>(), ms = pd::ms_ssim(a, b).item<double>(),
                 p = pd::psnr(a, b).item<double>();
    EXPECT_LT(s, last_s) << sigma;
    EXPECT_LT(ms, last_ms) << sigma;
    EXPECT_LT(p, last_p) << sigma;
    last_s = s;
    last_ms = ms;
    last_p = p;
  }
  EXPECT_LT(last_s, 0.8);
}

TEST(Metrics, SsimAndMsSsimGradientsMatchFiniteDifferences) {
  torch::Tensor a0 = test_image(1, 1, 23, 24, 8).to(torch::kFloat64), b = noisy(a0, 0.1, 9).to(torch::kFloat64);
  const int y = 9, x = 11;
  for (int scales : {0, 2}) {  // 0: ssim, 2: ms_ssim with two scales
    auto f = [&](const torch::Tensor& a) { return scales ? pd::ms_ssim(a, b, scales) : pd::ssim(a, b); };
    torch::Tensor a = a0.clone().requires_grad_(true);
    f(a).sum().backward();
    const double analytic = a.grad()[0][0][y][x].item<double>();
    const double eps = 1e-6;
    torch::Tensor ap = a0.clone(), am = a0.clone();
    ap[0][0][y][x] += eps;
    am[0][0][y][x] -= eps;
    const double numeric = (f(ap).item<double>() - f(am).item<double>()) / (2 * eps);
    EXPECT_GT(std::abs(numeric), 1e-5) << scales;  // the pixel matters
    EXPECT_NEAR(analytic, numeric, 1e-6 + 1e-4 * std::abs(numeric)) << scales;
  }
}

TEST(Metrics, ScalesAndSizesAreChecked) {
  EXPECT_EQ(pd::ms_ssim_scales(176), 5);
  EXPECT_EQ(pd::ms_ssim_scales(1000), 5);
  EXPECT_EQ(pd::ms_ssim_scales(175), 4);
  EXPECT_EQ(pd::ms_ssim_scales(88), 4);
  EXPECT_EQ(pd::ms_ssim_scales(87), 3);
  EXPECT_EQ(pd::ms_ssim_scales(22), 2);
  EXPECT_EQ(pd::ms_ssim_scales(21), 1);
  EXPECT_EQ(pd::ms_ssim_scales(11), 1);
  EXPECT_THROW(pd::ms_ssim_scales(10), pd::Error);
  torch::Tensor a = test_image(1, 3, 44, 50, 10);
  EXPECT_NO_THROW(pd::ms_ssim(a, a, 3));
  EXPECT_THROW(pd::ms_ssim(a, a, 4), pd::Error);  // needs 88 px
  EXPECT_THROW(pd::ms_ssim(a, a, 0), pd::Error);
  EXPECT_THROW(pd::ms_ssim(a, a, 6), pd::Error);
  EXPECT_THROW(pd::ssim(a.narrow(2, 0, 10), a.narrow(2, 0, 10)), pd::Error);  // below the window
  EXPECT_THROW(pd::ssim(a, a.narrow(3, 0, 40)), pd::Error);                   // shapes differ
  EXPECT_THROW(pd::ssim(a[0], a[0]), pd::Error);                              // not (B,C,H,W)
}

TEST(Metrics, DiceLossPerBatchElement) {
  torch::Tensor target = torch::zeros({3, 1, 8, 8});
  target[0].narrow(1, 2, 4).fill_(1);  // 32 pixels
  target[1].narrow(1, 0, 1).fill_(1);  // 8 pixels
  torch::Tensor pred = torch::zeros({3, 1, 8, 8});
  pred[0] = target[0];                 // perfect
  pred[2].fill_(0.5);                  // against an empty target
  torch::Tensor l = pd::dice_loss(pred, target);
  ASSERT_EQ(l.sizes(), torch::IntArrayRef({3}));
  EXPECT_NEAR(l[0].item<double>(), 0.0, 1e-6);
  EXPECT_NEAR(l[1].item<double>(), std::log(9.0), 1e-5);          // -log(1 / (8 + 1))
  EXPECT_NEAR(l[2].item<double>(), -std::log(1.0 / 33.0), 1e-5);  // -log(1 / (32 + 1))
  EXPECT_NEAR(pd::dice_loss(torch::zeros({1, 1, 4, 4}), torch::zeros({1, 1, 4, 4})).item<double>(), 0.0, 1e-7);
  EXPECT_THROW(pd::dice_loss(torch::zeros({1, 2, 4, 4}), torch::zeros({1, 2, 4, 4})), pd::Error);
}

TEST(Metrics, PersonCropPadsWidensAndClips) {
  const int W = 100, H = 80;
  pd::Mask a = rect_mask(W, H, 20, 10, 40, 50), b = rect_mask(W, H, 30, 20, 60, 30);
  // Union [20,60) x [10,50): 40 x 40, padded by 2 px per side.
  EXPECT_EQ(pd::person_crop(a, b, 0.05, 0), (std::array<int, 4>{18, 8, 62, 52}));
  EXPECT_EQ(pd::person_crop(a, b, 0.0, 0), (std::array<int, 4>{20, 10, 60, 50}));
  // Widened, centred, to 60 px: x [10,70); y would be [-0,60) centred on [8,52) -> [0,60).
  EXPECT_EQ(pd::person_crop(a, b, 0.05, 60), (std::array<int, 4>{10, 0, 70, 60}));
  // At the border: the padding is clipped and the widening shifted inside the image.
  pd::Mask c = rect_mask(W, H, 0, 70, 10, 80), empty = rect_mask(W, H, 0, 0, 0, 0);
  EXPECT_EQ(pd::person_crop(c, empty, 0.1, 0), (std::array<int, 4>{0, 69, 11, 80}));
  EXPECT_EQ(pd::person_crop(c, empty, 0.1, 30), (std::array<int, 4>{0, 50, 30, 80}));
  EXPECT_EQ(pd::person_crop(empty, c, 0.1, 30), (std::array<int, 4>{0, 50, 30, 80}));
  // A minimum larger than the image: the whole image on that axis.
  EXPECT_EQ(pd::person_crop(a, b, 0.05, 90), (std::array<int, 4>{0, 0, 90, 80}));
  EXPECT_EQ(pd::person_crop(a, b, 0.05, 176), (std::array<int, 4>{0, 0, 100, 80}));
  EXPECT_EQ(pd::person_crop(empty, empty), (std::array<int, 4>{0, 0, 100, 80}));
  EXPECT_THROW(pd::person_crop(a, rect_mask(W, H + 1, 0, 0, 1, 1)), pd::Error);
}

}  // namespace
