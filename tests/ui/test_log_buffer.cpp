// The log panel's ring (ui/log_buffer.h).
#include <gtest/gtest.h>

#include "ui/log_buffer.h"

using namespace pd::ui;

TEST(LogBuffer, KeepsTheNewestLines) {
  LogBuffer log;
  for (int i = 0; i < 1500; ++i) log.add(pd::LogLevel::Info, std::to_string(i));
  EXPECT_EQ(log.count(), 1500u);
  EXPECT_EQ(log.lines().size(), 1000u);
  EXPECT_EQ(log.last().text, "1499");
}

TEST(LogBuffer, ClearKeepsTheCount) {
  LogBuffer log;
  EXPECT_EQ(log.last().text, "");
  log.add(pd::LogLevel::Warning, "w");
  log.clear();
  EXPECT_TRUE(log.lines().empty());
  EXPECT_EQ(log.count(), 1u);
}
