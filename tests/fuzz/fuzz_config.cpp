// libFuzzer target: the JSON configs (fit_body.json: load_body_fit_options; fit_outfit.json:
// load_outfit_fit_options; drape_*.json: parse_drape_config, parse_train_options;
// renderer_*.json: load_renderer_config; capture_appearance.json: load_capture_train_config;
// garments.json: load_garment_config). The first byte picks the reader.
#include "core/appearance/capture_train.h"
#include "core/appearance/renderer.h"
#include "core/drape/network.h"
#include "core/drape/train.h"
#include "core/fit/body_fit.h"
#include "core/fit/outfit_fit.h"
#include "core/garment/templates.h"
#include "tests/fuzz/fuzz_util.h"

PD_FUZZ_INITIALIZE((void)0)

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  const std::string path = pd_fuzz::write_input("config.json", text);
  switch (data[0] % 7) {
    case 0: PD_FUZZ_TRY((void)pd::load_body_fit_options(path)); break;
    case 1: PD_FUZZ_TRY((void)pd::load_outfit_fit_options(path)); break;
    case 2: PD_FUZZ_TRY((void)pd::parse_drape_config(text, "config.json")); break;
    case 3: PD_FUZZ_TRY((void)pd::parse_train_options(text, "config.json")); break;
    case 4: PD_FUZZ_TRY((void)pd::load_renderer_config(path)); break;
    case 5: PD_FUZZ_TRY((void)pd::load_capture_train_config(path)); break;
    case 6: PD_FUZZ_TRY((void)pd::load_garment_config(path)); break;
  }
  return 0;
}
