// libFuzzer target: appearance and renderer files (core/appearance/appearance_file.h
// load_appearance, load_renderer; core/appearance/appearance_archive.h reads both). The first byte
// picks the loader; zip CRCs are fixed up first so the mutations reach the records.
#include <torch/torch.h>

#include "core/appearance/appearance_file.h"
#include "tests/fuzz/fuzz_util.h"

PD_FUZZ_INITIALIZE(torch::set_num_threads(1))

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string bytes = pd_fuzz::fix_zip_crcs(std::string(reinterpret_cast<const char*>(data) + 1, size - 1));
  const std::string path = pd_fuzz::write_input("appearance.pt", bytes);
  if (data[0] & 1)
    PD_FUZZ_TRY((void)pd::load_renderer(path));
  else
    PD_FUZZ_TRY((void)pd::load_appearance(path));
  return 0;
}
