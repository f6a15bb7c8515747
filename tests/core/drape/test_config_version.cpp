#include <gtest/gtest.h>

#include <string>

#include "core/drape/network.h"
#include "core/util/error.h"
#include "core/util/files.h"

TEST(DrapeConfigVersion, ANewerVersionIsAClearError) {
  std::string text = pd::read_file(pd::asset_path("configs/drape_fast.json"));
  EXPECT_NO_THROW(pd::parse_drape_config(text, "drape_fast.json"));
  const auto at = text.find("\"version\": 1");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 12, "\"version\": 3");
  try {
    pd::parse_drape_config(text, "drape_fast.json");
    FAIL() << "expected pd::Error";
  } catch (const pd::Error& e) {
    EXPECT_NE(std::string(e.what()).find("drape_fast.json: key 'version'"), std::string::npos) << e.what();
  }
}
