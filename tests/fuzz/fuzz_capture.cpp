// libFuzzer target: capture folders (core/appearance/capture.h load_capture). The input is the
// folder's files joined by pd_fuzz::kSeparator in the order capture.json, truth.json, then the
// one frame "train/0000": .png, _cloth.png, _person.png, _keypoints.json.
#include "core/appearance/capture.h"
#include "tests/fuzz/fuzz_util.h"

PD_FUZZ_INITIALIZE((void)0)

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const char* const kFiles[] = {"capture.json",        "truth.json",          "train/0000.png",
                                       "train/0000_cloth.png", "train/0000_person.png", "train/0000_keypoints.json"};
  auto parts = pd_fuzz::split_parts(std::string(reinterpret_cast<const char*>(data), size), 6);
  const std::string dir = pd_fuzz::fresh_dir("capture");
  for (size_t i = 0; i < parts.size(); ++i) pd_fuzz::write_input(std::string("capture/") + kFiles[i], parts[i]);
  PD_FUZZ_TRY((void)pd::load_capture(dir));
  pd::CaptureLoadOptions small;
  small.width = 16;
  small.truth = false;
  PD_FUZZ_TRY((void)pd::load_capture(dir, small));
  return 0;
}
