// libFuzzer target: CLOTH3D info.mat (core/garment/cloth3d.h read_cloth3d_info, MATLAB v5 through
// core/io/mat5.h); an accepted info's arrays must match its frame count.
#include "core/garment/cloth3d.h"
#include "tests/fuzz/fuzz_util.h"

PD_FUZZ_INITIALIZE((void)0)

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = pd_fuzz::write_input("info.mat", std::string(reinterpret_cast<const char*>(data), size));
  PD_FUZZ_TRY({
    pd::Cloth3dInfo info = pd::read_cloth3d_info(path);
    if (info.poses.size() != size_t(info.num_frames) * 72 || info.trans.size() != size_t(info.num_frames) * 3)
      __builtin_trap();
  });
  return 0;
}
