// AppState without a window: error capture.
#include <gtest/gtest.h>

#include "core/util/error.h"
#include "ui/app_state.h"

using namespace pd::ui;

TEST(UiState, GuardedActionShowsTheErrorInsteadOfThrowing) {
  AppState s;
  const bool ok = guarded(s, "Opening foo.npz", [] { pd::throw_error("foo.npz", "missing key 'weights'"); });
  EXPECT_FALSE(ok);
  EXPECT_EQ(s.modal_title, "Opening foo.npz failed");
  EXPECT_NE(s.modal_message.find("missing key 'weights'"), std::string::npos);
  EXPECT_TRUE(guarded(s, "nothing", [] {}));
}
