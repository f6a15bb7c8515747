// libFuzzer target: fit session folders (core/io/session_io.h read_session_folder,
// core/fit/fit_session.h load_session). The input is the folder's files joined by
// pd_fuzz::kSeparator in the order session.json, keypoints.json, outfit.ply.
#include "core/fit/fit_session.h"
#include "core/io/session_io.h"
#include "tests/fuzz/fuzz_util.h"

PD_FUZZ_INITIALIZE((void)0)

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const char* const kFiles[] = {"session.json", "keypoints.json", "outfit.ply"};
  auto parts = pd_fuzz::split_parts(std::string(reinterpret_cast<const char*>(data), size), 3);
  const std::string dir = pd_fuzz::fresh_dir("session");
  for (size_t i = 0; i < parts.size(); ++i) pd_fuzz::write_input(std::string("session/") + kFiles[i], parts[i]);
  PD_FUZZ_TRY((void)pd::read_session_folder(dir));
  PD_FUZZ_TRY((void)pd::load_session(dir));
  return 0;
}
