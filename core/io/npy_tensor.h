// Conversions between NpyArray (core/io/npz.h) and torch tensors.
#pragma once
#include <torch/types.h>

#include "core/io/npz.h"

namespace pd {

// Numeric npy -> tensor of the same element type (float32, float64, int32,
// int64, uint8, bool, int16, int8; uint16/uint32/uint64 become int64).
// Throws pd::Error naming `where` for non-numeric dtypes.
torch::Tensor npy_to_tensor(const NpyArray& array, const std::string& where);
// Tensor (any device/layout) -> npy in C order; dtype kept (float32 -> "<f4", ...).
NpyArray tensor_to_npy(const torch::Tensor& tensor);

}  // namespace pd
