// libFuzzer target: PLY point files (core/io/ply.h read_points_ply, from a file); accepted
// points must be finite and a multiple of 3 floats.
#include <cmath>

#include "core/io/ply.h"
#include "tests/fuzz/fuzz_util.h"

PD_FUZZ_INITIALIZE((void)0)

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = pd_fuzz::write_input("points.ply", std::string(reinterpret_cast<const char*>(data), size));
  PD_FUZZ_TRY({
    std::vector<float> points = pd::read_points_ply(path);
    if (points.size() % 3 != 0) __builtin_trap();
    for (float v : points)
      if (!std::isfinite(v)) __builtin_trap();
  });
  return 0;
}
