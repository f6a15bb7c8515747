// The workflow steps (ui/workflow.h): the enum, its names, the step list's order.
#include <gtest/gtest.h>

#include "core/util/error.h"
#include "ui/panels.h"
#include "ui/workflow.h"

using namespace pd::ui;

TEST(Workflow, NamesRoundTripAndUnknownNamesAreErrors) {
  for (int i = 0; i < kStepCount; ++i) {
    const Step st = step_at(i);
    EXPECT_EQ(static_cast<int>(st), i);
    EXPECT_EQ(step_from_name(step_name(st)), st) << step_name(st);
  }
  EXPECT_STREQ(step_name(Step::PoseShape), "Pose & Shape");
  EXPECT_THROW(step_from_name("Pose"), pd::Error);
  EXPECT_THROW(step_at(kStepCount), pd::Error);
  EXPECT_THROW(step_at(-1), pd::Error);
}

TEST(Workflow, StepListIsInTheEnumsOrder) {
  const auto& steps = workflow_steps();
  ASSERT_EQ(static_cast<int>(steps.size()), kStepCount);
  for (int i = 0; i < kStepCount; ++i) EXPECT_EQ(static_cast<int>(steps[i].step), i);
  // Every step has its controls (a step without them would be shown disabled).
  for (const auto& st : steps) EXPECT_TRUE(st.draw) << step_name(st.step);
}
