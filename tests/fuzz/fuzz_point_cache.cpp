// libFuzzer target: CLOTH3D point caches (core/garment/cloth3d.h read_point_cache: .pc2 float
// and .pc16 half, by extension; the first byte picks which). An accepted cache's size must match
// its declared points x frames, all finite.
#include <cmath>

#include "core/garment/cloth3d.h"
#include "tests/fuzz/fuzz_util.h"

PD_FUZZ_INITIALIZE((void)0)

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  const std::string path = pd_fuzz::write_input((data[0] & 1) ? "cache.pc16" : "cache.pc2", bytes);
  PD_FUZZ_TRY({
    pd::PointCache c = pd::read_point_cache(path);
    if (c.xyz.size() != size_t(c.num_points) * size_t(c.num_frames) * 3) __builtin_trap();
    for (float v : c.xyz)
      if (!std::isfinite(v)) __builtin_trap();
  });
  return 0;
}
