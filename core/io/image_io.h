// Image <-> tensor conversions of the core (torch side); the image type and the file,
// folder, video and crop functions are torch-free in core/io/image.h.
#pragma once
#include <torch/types.h>

#include "core/io/image.h"

namespace pd {

// (C,H,W) float32 in [0,1] <-> ImageU8 (C = channels).
torch::Tensor image_to_tensor(const ImageU8& image);
ImageU8 tensor_to_image(const torch::Tensor& chw);

}  // namespace pd
