// Small helpers shared by the appearance tests.
#pragma once
#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

#include "core/io/mask.h"
#include "core/util/error.h"

// A W x H mask set on [x0,x1) x [y0,y1).
inline pd::Mask rect_mask(int W, int H, int x0, int y0, int x1, int y1) {
  pd::Mask m;
  m.width = W;
  m.height = H;
  m.data.assign(size_t(W) * H, 0);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) m.at(x, y) = 1;
  return m;
}

// Runs `f`, expecting a pd::Error whose message holds every one of `parts`.
inline void expect_error(const std::function<void()>& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "expected a pd::Error mentioning " << parts.front();
  } catch (const pd::Error& e) {
    for (const std::string& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}
