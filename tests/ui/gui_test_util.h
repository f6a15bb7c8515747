// Helpers shared by the GUI tests (they run the real loop in a GLFW window under xvfb-run).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include "render/image.h"
#include "tests/temp_dir.h"
#include "ui/gui_app.h"

namespace pd::ui::testing {

using ::TempDir;  // tests/temp_dir.h

// Frame budgets in the GUI tests are ceilings: a test ends as soon as what it waits for has
// happened. Under ASan + UBSan (POINTDRAPE_SANITIZE) the fits and the drapes they wait for take
// 4-10x the CPU, so the ceilings are this many times larger there; what is checked is the same.
#if defined(__SANITIZE_ADDRESS__)
constexpr int kFrameBudgetScale = 10;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr int kFrameBudgetScale = 10;
#else
constexpr int kFrameBudgetScale = 1;
#endif
#else
constexpr int kFrameBudgetScale = 1;
#endif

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

// Largest element-wise difference of two clouds (infinity when the sizes differ).
inline double max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  if (a.size() != b.size()) return INFINITY;
  double m = 0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, double(std::abs(a[i] - b[i])));
  return m;
}


// A GUI run of `frames` counted frames in a width x height window, no state file.
inline GuiOptions window_options(int frames, int width, int height) {
  GuiOptions opt;
  opt.frames = frames;
  opt.width = width;
  opt.height = height;
  return opt;
}

}  // namespace pd::ui::testing
