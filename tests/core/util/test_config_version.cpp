#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/json.h"

namespace {

std::string error_of(const nlohmann::json& j) {
  try {
    pd::check_config_version(j, "cfg.json");
  } catch (const pd::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ConfigVersion, AcceptsVersionOneAndAMissingKey) {
  EXPECT_EQ(error_of(nlohmann::json::parse(R"({"version": 1, "a": 2})")), "");
  EXPECT_EQ(error_of(nlohmann::json::parse(R"({"a": 2})")), "");
}

TEST(ConfigVersion, RejectsOtherVersionsNamingTheFileAndKey) {
  for (const char* text : {R"({"version": 2})", R"({"version": "1"})", R"({"version": 1.5})", R"({"version": null})"}) {
    const std::string e = error_of(nlohmann::json::parse(text));
    EXPECT_NE(e.find("cfg.json"), std::string::npos) << text;
    EXPECT_NE(e.find("version"), std::string::npos) << text;
    EXPECT_NE(e.find("expected 1"), std::string::npos) << text;
  }
  EXPECT_NE(error_of(nlohmann::json::parse("[1, 2]")).find("expected a JSON object"), std::string::npos);
}

// Every shipped config states its format version, so a later format change can tell them apart.
TEST(ConfigVersion, EveryShippedConfigSaysVersionOne) {
  int n = 0;
  for (const char* dir : {"configs", "poses"}) {
    for (const auto& e : std::filesystem::directory_iterator(pd::asset_path(dir))) {
      if (e.path().extension() != ".json") continue;
      const nlohmann::json j = pd::parse_json(pd::read_file(e.path().string()), e.path().string());
      ASSERT_TRUE(j.contains("version")) << e.path();
      EXPECT_EQ(j["version"], 1) << e.path();
      ++n;
    }
  }
  EXPECT_GE(n, 7);
}
