// libFuzzer target: draping model files (core/drape/model_file.h load_drape_model: the zip and
// CRC checks of core/io/torch_archive.h, then libtorch's archive reader, the config record and the
// weights' shapes and finiteness).
#include <torch/torch.h>

#include "core/drape/model_file.h"
#include "tests/fuzz/fuzz_util.h"

PD_FUZZ_INITIALIZE(torch::set_num_threads(1))

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes = pd_fuzz::fix_zip_crcs(std::string(reinterpret_cast<const char*>(data), size));
  const std::string path = pd_fuzz::write_input("model.pt", bytes);
  PD_FUZZ_TRY((void)pd::load_drape_model(path));
  return 0;
}
