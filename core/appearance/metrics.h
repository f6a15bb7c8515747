// Image metrics and losses of the appearance (torch, differentiable).
// Images are (B,C,H,W) float32 in [0,1]. SSIM: Gaussian window 11, sigma 1.5,
// K1 0.01, K2 0.03, L = 1, per channel and averaged (Wang et al. 2004). MS-SSIM:
// 5 scales with 2x2 average pooling, weights 0.0448 0.2856 0.3001 0.2363 0.1333,
// contrast-structure at every scale, luminance at the coarsest (Wang et al. 2003).
#pragma once
#include <array>

#include <torch/torch.h>

#include "core/io/mask.h"

namespace pd {

torch::Tensor ssim(const torch::Tensor& a, const torch::Tensor& b);  // (B) mean SSIM
// `scales` 1..5 (the weights renormalised over the scales used); the short side must be
// at least 11 * 2^(scales-1) pixels, else pd::Error. For losses on small crops use
// ms_ssim_scales(short side) to pick the most that fit.
torch::Tensor ms_ssim(const torch::Tensor& a, const torch::Tensor& b, int scales = 5);  // (B)
int ms_ssim_scales(int short_side);
torch::Tensor psnr(const torch::Tensor& a, const torch::Tensor& b);  // (B) dB, peak 1
// -log(Dice) of a predicted mask (B,1,H,W) in (0,1) against a target in {0,1}; (B).
torch::Tensor dice_loss(const torch::Tensor& pred, const torch::Tensor& target);

// The scoring crop: the bounding box of the union of two person masks, padded by `pad`
// of its size on each side, then widened (centred, within the image) to at least
// `min_side` pixels per side where the image allows. {x0, y0, x1, y1} exclusive end.
std::array<int, 4> person_crop(const Mask& a, const Mask& b, double pad = 0.05, int min_side = 176);

}  // namespace pd
