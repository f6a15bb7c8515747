// libFuzzer target: image and mask files (core/io/image.h load_image, core/io/mask.h
// load_cloth_mask: PNG/JPEG decode through OpenCV, the size limits, the label-map / alpha /
// binary detection). The first byte picks the file extension and the mask format.
#include "core/io/image.h"
#include "core/io/mask.h"
#include "tests/fuzz/fuzz_util.h"

PD_FUZZ_INITIALIZE((void)0)

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const int selector = data[0];
  const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  const std::string path = pd_fuzz::write_input((selector & 1) ? "image.jpg" : "image.png", bytes);
  PD_FUZZ_TRY((void)pd::load_image(path, (selector & 2) != 0));
  static const pd::MaskFormat kFormats[] = {pd::MaskFormat::Auto, pd::MaskFormat::Binary, pd::MaskFormat::Labels,
                                            pd::MaskFormat::RgbaAlphaMinusRed};
  pd::MaskOptions options;
  options.format = kFormats[(selector >> 2) & 3];
  options.allow_empty = (selector & 16) != 0;
  PD_FUZZ_TRY((void)pd::load_cloth_mask(path, options));
  return 0;
}
