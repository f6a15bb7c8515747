#include <gtest/gtest.h>

#include <string>

#include "core/fit/body_fit.h"
#include "core/fit/outfit_fit.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "tests/temp_dir.h"

// A fit config of another format version is refused with the file and key named, instead of
// being read as if it were this build's format.
TEST(FitConfigs, ANewerVersionIsAClearError) {
  TempDir tmp("pd_fit_config_version");
  const std::string path = (tmp.dir / "fit.json").string();
  pd::write_file_atomic(path, R"({"version": 2, "focal": 5000})");
  for (int which = 0; which < 2; ++which) {
    try {
      if (which == 0) pd::load_body_fit_options(path);
      else pd::load_outfit_fit_options(path);
      FAIL() << "expected pd::Error";
    } catch (const pd::Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(path), std::string::npos) << m;
      EXPECT_NE(m.find("'version'"), std::string::npos) << m;
    }
  }
  pd::write_file_atomic(path, R"({"version": 1, "starts": 3})");
  EXPECT_EQ(pd::load_outfit_fit_options(path).starts, 3);
}
