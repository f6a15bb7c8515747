// libFuzzer target: OpenPose JSON keypoints (core/io/keypoints.h): the text parser, the file
// reader that picks a person, and a capture-style folder of per-frame keypoint files read the
// same way; an accepted file must survive a write/parse round trip.
#include "core/io/keypoints.h"
#include "tests/fuzz/fuzz_util.h"

PD_FUZZ_INITIALIZE((void)0)

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  PD_FUZZ_TRY({
    auto people = pd::parse_openpose_json(bytes, "fuzz.json");
    auto back = pd::parse_openpose_json(pd::openpose_json(people), "round trip");
    if (back.size() != people.size()) __builtin_trap();
  });
  // A folder of frames: each part is one frame's keypoints file, read like a file given by path.
  const std::string dir = pd_fuzz::fresh_dir("keypoints");
  auto parts = pd_fuzz::split_parts(bytes, 4);
  for (size_t i = 0; i < parts.size(); ++i) {
    const std::string path = pd_fuzz::write_input("keypoints/" + std::to_string(i) + "_keypoints.json", parts[i]);
    PD_FUZZ_TRY((void)pd::read_openpose(path));
    PD_FUZZ_TRY((void)pd::read_openpose(path, 1));
  }
  (void)dir;
  return 0;
}
