// Helpers shared by the GUI tests (they run the real loop in a GLFW window under xvfb-run).
#pragma once
#include <cstdlib>
#include <string>

#include "render/image.h"

namespace pd::ui::testing {

inline bool have_display() {
  const char* d = std::getenv("DISPLAY");
  return d && *d;
}

// Where a test writes its last frame for docs/images: $PD_SCREENSHOT_DIR/<name>, or "" (none)
// when the variable is unset.
inline std::string screenshot_path(const std::string& name) {
  const char* d = std::getenv("PD_SCREENSHOT_DIR");
  return d && *d ? std::string(d) + "/" + name : std::string();
}

// Fraction of pixels in [x0,x1) x [y0,y1) whose colour differs by more than `threshold`
// (max over RGB) between two images of the same size.
inline double changed_fraction(const render::RgbaImage& a, const render::RgbaImage& b, int x0, int y0, int x1, int y1,
                               int threshold = 30) {
  if (a.width != b.width || a.height != b.height) return 1.0;
  long n = 0, changed = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const uint8_t *p = a.at(x, y), *q = b.at(x, y);
      int d = 0;
      for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(p[c]) - int(q[c])));
      changed += d > threshold;
      ++n;
    }
  return n ? double(changed) / n : 0.0;
}

}  // namespace pd::ui::testing
