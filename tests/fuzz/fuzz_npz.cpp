// libFuzzer target: .npz archives (core/io/npz.h parse_npz, a zip of .npy files) and the body
// model loader that reads one (core/body/body_model.h load_body_model, from a file); zip CRCs are
// fixed up first so the mutations reach the .npy parser.
#include <torch/torch.h>

#include "core/body/body_model.h"
#include "core/io/npz.h"
#include "tests/fuzz/fuzz_util.h"

PD_FUZZ_INITIALIZE(torch::set_num_threads(1))

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes = pd_fuzz::fix_zip_crcs(std::string(reinterpret_cast<const char*>(data), size));
  PD_FUZZ_TRY({
    pd::NpzArchive arrays = pd::parse_npz(bytes, "fuzz.npz");
    for (const auto& [key, a] : arrays) (void)a.to_floats();
  });
  const std::string path = pd_fuzz::write_input("body.npz", bytes);
  PD_FUZZ_TRY((void)pd::load_body_model(path));
  return 0;
}
