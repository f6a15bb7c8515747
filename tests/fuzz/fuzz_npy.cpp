// libFuzzer target: one .npy array (core/io/npz.h parse_npy) and its conversion to a tensor
// (core/io/npy_tensor.h npy_to_tensor), then a serialise/parse round trip of what was accepted.
#include <torch/torch.h>

#include "core/io/npy_tensor.h"
#include "core/io/npz.h"
#include "tests/fuzz/fuzz_util.h"

PD_FUZZ_INITIALIZE(torch::set_num_threads(1))

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  PD_FUZZ_TRY({
    pd::NpyArray a = pd::parse_npy(bytes, "fuzz.npy");
    (void)a.to_floats();
    pd::NpyArray back = pd::parse_npy(pd::serialize_npy(a), "round trip");
    if (back.shape != a.shape) __builtin_trap();  // an accepted array must round-trip
    (void)pd::npy_to_tensor(a, "fuzz.npy");
  });
  return 0;
}
