// Image metrics and losses of the appearance (see metrics.h).
//
// SSIM is computed on the "valid" part of the image only: the 11x11 Gaussian window is
// applied without padding (as in Wang et al.'s reference code and pytorch_msssim), so an
// (H,W) image gives an (H-10,W-10) SSIM map and no border value is invented.
#include "core/appearance/metrics.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/util/error.h"

namespace pd {
namespace {

constexpr int kWindow = 11;
constexpr double kSigma = 1.5;
constexpr double kC1 = 0.01 * 0.01;  // (K1 L)^2, L = 1
constexpr double kC2 = 0.03 * 0.03;  // (K2 L)^2
constexpr std::array<double, 5> kMsWeights{0.0448, 0.2856, 0.3001, 0.2363, 0.1333};

// Both images (B,C,H,W), same shape, floating point; `min_side` pixels at least.
void check_pair(const torch::Tensor& a, const torch::Tensor& b, const char* what, int64_t min_side) {
  if (!a.defined() || !b.defined()) throw_error(what, "undefined image tensor");
  if (a.dim() != 4 || a.sizes() != b.sizes())
    throw_error(what, "expected two (B,C,H,W) images of the same shape, got " + c10::str(a.sizes()) + " and " +
                          c10::str(b.sizes()));
  if (!a.is_floating_point() || a.scalar_type() != b.scalar_type())
    throw_error(what, "expected two floating-point images of the same dtype");
  if (std::min(a.size(2), a.size(3)) < min_side)
    throw_error(what, "images of " + std::to_string(a.size(3)) + "x" + std::to_string(a.size(2)) +
                          " are smaller than the " + std::to_string(min_side) + " px this needs");
}

// Separable Gaussian blur of every channel, valid part only: (B,C,H,W) -> (B,C,H-10,W-10).
torch::Tensor gaussian_blur_valid(const torch::Tensor& x) {
  const int64_t channels = x.size(1);
  torch::Tensor g = torch::arange(kWindow, x.options()) - (kWindow - 1) / 2.0;
  g = torch::exp(-(g * g) / (2 * kSigma * kSigma));
  g = g / g.sum();
  torch::Tensor gy = g.view({1, 1, kWindow, 1}).expand({channels, 1, kWindow, 1}).contiguous();
  torch::Tensor gx = g.view({1, 1, 1, kWindow}).expand({channels, 1, 1, kWindow}).contiguous();
  namespace F = torch::nn::functional;
  torch::Tensor y = F::conv2d(x, gy, F::Conv2dFuncOptions().groups(channels));
  return F::conv2d(y, gx, F::Conv2dFuncOptions().groups(channels));
}

// Per-channel means over the valid window positions of the SSIM map and of its
// contrast-structure factor: both (B,C).
struct SsimTerms {
  torch::Tensor ssim, cs;
};

SsimTerms ssim_terms(const torch::Tensor& a, const torch::Tensor& b) {
  // One blur of the five stacked moments: a, b, a^2, b^2, ab.
  const int64_t B = a.size(0), C = a.size(1);
  torch::Tensor stacked = torch::cat({a, b, a * a, b * b, a * b}, 1);
  torch::Tensor m = gaussian_blur_valid(stacked);
  torch::Tensor mu_a = m.narrow(1, 0, C), mu_b = m.narrow(1, C, C);
  torch::Tensor var_a = m.narrow(1, 2 * C, C) - mu_a * mu_a;
  torch::Tensor var_b = m.narrow(1, 3 * C, C) - mu_b * mu_b;
  torch::Tensor cov = m.narrow(1, 4 * C, C) - mu_a * mu_b;
  torch::Tensor cs_map = (2 * cov + kC2) / (var_a + var_b + kC2);
  torch::Tensor lum_map = (2 * mu_a * mu_b + kC1) / (mu_a * mu_a + mu_b * mu_b + kC1);
  SsimTerms t;
  t.ssim = (lum_map * cs_map).reshape({B, C, -1}).mean(2);
  t.cs = cs_map.reshape({B, C, -1}).mean(2);
  return t;
}

}  // namespace

torch::Tensor ssim(const torch::Tensor& a, const torch::Tensor& b) {
  check_pair(a, b, "ssim", kWindow);
  return ssim_terms(a, b).ssim.mean(1);
}

int ms_ssim_scales(int short_side) {
  if (short_side < kWindow)
    throw_error("ms_ssim", "a short side of " + std::to_string(short_side) + " px is below the " +
                               std::to_string(kWindow) + " px SSIM window");
  int s = 1;
  while (s < 5 && short_side >= kWindow * (1 << s)) ++s;
  return s;
}

torch::Tensor ms_ssim(const torch::Tensor& a, const torch::Tensor& b, int scales) {
  if (scales < 1 || scales > 5) throw_error("ms_ssim: scales", "expected 1..5, got " + std::to_string(scales));
  check_pair(a, b, "ms_ssim", int64_t(kWindow) << (scales - 1));
  double weight_sum = 0;
  for (int i = 0; i < scales; ++i) weight_sum += kMsWeights[i];
  // Negative contrast-structure values (anti-correlated images) would make the fractional
  // powers NaN: they are clamped to a small positive floor (zero gradient below it).
  constexpr double kFloor = 1e-6;
  torch::Tensor x = a, y = b;
  torch::Tensor result;  // (B,C): product over scales of term^weight
  for (int i = 0; i < scales; ++i) {
    SsimTerms t = ssim_terms(x, y);
    const bool coarsest = i == scales - 1;
    torch::Tensor term = (coarsest ? t.ssim : t.cs).clamp_min(kFloor).pow(kMsWeights[i] / weight_sum);
    result = result.defined() ? result * term : term;
    if (!coarsest) {
      x = torch::avg_pool2d(x, 2, 2);
      y = torch::avg_pool2d(y, 2, 2);
    }
  }
  return result.mean(1);
}

torch::Tensor psnr(const torch::Tensor& a, const torch::Tensor& b) {
  check_pair(a, b, "psnr", 1);
  // Identical images: the MSE floor 1e-10 caps the value at 100 dB (finite, not +inf).
  torch::Tensor mse = (a - b).pow(2).reshape({a.size(0), -1}).mean(1).clamp_min(1e-10);
  return -10.0 * torch::log10(mse);
}

torch::Tensor dice_loss(const torch::Tensor& pred, const torch::Tensor& target) {
  if (!pred.defined() || !target.defined() || pred.dim() != 4 || pred.size(1) != 1 ||
      pred.sizes() != target.sizes())
    throw_error("dice_loss", "expected a predicted mask and a target of the same shape (B,1,H,W), got " +
                                 (pred.defined() ? c10::str(pred.sizes()) : "undefined") + " and " +
                                 (target.defined() ? c10::str(target.sizes()) : "undefined"));
  const int64_t B = pred.size(0);
  torch::Tensor p = pred.reshape({B, -1}), q = target.to(pred.scalar_type()).reshape({B, -1});
  // Smoothing 1 in numerator and denominator: two empty masks score Dice 1 (loss 0),
  // and the loss stays finite for an all-zero prediction.
  torch::Tensor dice = (2 * (p * q).sum(1) + 1) / (p.sum(1) + q.sum(1) + 1);
  return -torch::log(dice);
}

std::array<int, 4> person_crop(const Mask& a, const Mask& b, double pad, int min_side) {
  if (a.width != b.width || a.height != b.height || a.width <= 0 || a.height <= 0)
    throw_error("person_crop", "expected two masks of the same non-zero size, got " + std::to_string(a.width) +
                                   "x" + std::to_string(a.height) + " and " + std::to_string(b.width) + "x" +
                                   std::to_string(b.height));
  const int W = a.width, H = a.height;
  const bool ea = a.count() == 0, eb = b.count() == 0;
  if (ea && eb) return {0, 0, W, H};  // nobody in either mask: the whole frame
  std::array<int, 4> box = ea ? b.bbox() : a.bbox();
  if (!ea && !eb) {
    const std::array<int, 4> bb = b.bbox();
    box = {std::min(box[0], bb[0]), std::min(box[1], bb[1]), std::max(box[2], bb[2]), std::max(box[3], bb[3])};
  }
  const int px = int(std::lround(pad * (box[2] - box[0]))), py = int(std::lround(pad * (box[3] - box[1])));
  box = {std::max(0, box[0] - px), std::max(0, box[1] - py), std::min(W, box[2] + px), std::min(H, box[3] + py)};
  // Widen one axis [lo, hi) to at least `side` within [0, size): centred, shifted inside.
  auto widen = [](int& lo, int& hi, int side, int size) {
    side = std::min(side, size);
    if (hi - lo >= side) return;
    lo -= (side - (hi - lo)) / 2;
    lo = std::clamp(lo, 0, size - side);
    hi = lo + side;
  };
  widen(box[0], box[2], min_side, W);
  widen(box[1], box[3], min_side, H);
  return box;
}

}  // namespace pd
