// read_opt / get_checked (core/util/json.h): a JSON number is range-checked before nlohmann
// converts it, so a huge float for an int key (the config fuzz target's finding: a renderer config
// whose "filters" held 3.27778e+123, undefined behaviour in nlohmann's cast) is a clear error.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/util/error.h"
#include "core/util/json.h"
#include "tests/test_util.h"

namespace {

template <class T>
std::string read_error(const std::string& text, T& value) {
  const nlohmann::json j = pd::parse_json(text, "cfg.json");
  return pd_test::error_of([&] { pd::read_opt(j, "k", value, "cfg.json"); });
}

}  // namespace

// The fuzz finding as it was found: a 124-digit integer literal, 3.2778e+123 (too long for a 64-bit
// integer, so nlohmann parses it as a double), in an array of ints. The error names the file, the key and the element; the value stays as it was.
TEST(JsonNumbers, AHugeFloatInAnIntArrayIsAnErrorNamingTheElement) {
  std::vector<int> filters{1, 2};
  const std::string digits = "32" + std::string(122, '7');
  const std::string e = read_error(R"({"k": [17, )" + digits + R"(, 64]})", filters);
  EXPECT_NE(e.find("cfg.json: key 'k'[1]: expected an integer from -2147483648 to 2147483647, got 3.27777"),
            std::string::npos)
      << e;
  EXPECT_EQ(filters, (std::vector<int>{1, 2}));
  // The same values in range are read.
  EXPECT_EQ(read_error(R"({"k": [17, 32, 64]})", filters), "");
  EXPECT_EQ(filters, (std::vector<int>{17, 32, 64}));
}

TEST(JsonNumbers, IntegerKeysTakeOnlyIntegersInTheirRange) {
  int i = 5;
  for (const char* bad : {"3.3e+123", "-1e300", "2147483648", "-2147483649", "1e10", "9223372036854775807",
                          "18446744073709551615", "2.5", "-0.5"}) {
    const std::string e = read_error(std::string(R"({"k": )") + bad + "}", i);
    EXPECT_NE(e.find("cfg.json: key 'k': expected an integer"), std::string::npos) << bad << ": " << e;
    EXPECT_EQ(i, 5) << bad;
  }
  // At the limits, and integral floats, are read exactly.
  EXPECT_EQ(read_error(R"({"k": 2147483647})", i), "");
  EXPECT_EQ(i, 2147483647);
  EXPECT_EQ(read_error(R"({"k": -2147483648})", i), "");
  EXPECT_EQ(i, -2147483648);
  EXPECT_EQ(read_error(R"({"k": 12.0})", i), "");
  EXPECT_EQ(i, 12);
  EXPECT_EQ(read_error(R"({"k": 2147483647.0})", i), "");
  EXPECT_EQ(i, 2147483647);
  EXPECT_NE(read_error(R"({"k": 2147483648.0})", i).find("expected an integer from"), std::string::npos);

  unsigned u = 3;
  EXPECT_NE(read_error(R"({"k": -1})", u).find("expected an integer from 0 to 4294967295, got -1"), std::string::npos);
  EXPECT_NE(read_error(R"({"k": 4294967296})", u).find("expected an integer from 0 to"), std::string::npos);
  EXPECT_EQ(u, 3u);
  EXPECT_EQ(read_error(R"({"k": 4294967295})", u), "");
  EXPECT_EQ(u, 4294967295u);

  uint64_t big = 0;
  EXPECT_EQ(read_error(R"({"k": 18446744073709551615})", big), "");
  EXPECT_EQ(big, 18446744073709551615ull);
  EXPECT_NE(read_error(R"({"k": 1.8446744073709552e19})", big).find("expected an integer from 0 to"),
            std::string::npos);
  int64_t s = 0;
  EXPECT_NE(read_error(R"({"k": 9223372036854775808})", s).find("expected an integer from"), std::string::npos);
  EXPECT_EQ(read_error(R"({"k": -9223372036854775808})", s), "");
  EXPECT_EQ(s, INT64_MIN);
}

TEST(JsonNumbers, FloatKeysRefuseValuesBeyondFloatRange) {
  float f = 0.5f;
  const std::string e = read_error(R"({"k": 1e39})", f);
  EXPECT_NE(e.find("cfg.json: key 'k': expected a number of magnitude up to"), std::string::npos) << e;
  EXPECT_NE(read_error(R"({"k": -1e300})", f).find("magnitude"), std::string::npos);
  EXPECT_EQ(f, 0.5f);
  EXPECT_EQ(read_error(R"({"k": 1e38})", f), "");
  EXPECT_FLOAT_EQ(f, 1e38f);
  EXPECT_EQ(read_error(R"({"k": 18446744073709551615})", f), "");  // any integer fits a float's range
  std::array<float, 2> a{1, 2};
  EXPECT_NE(read_error(R"({"k": [0.5, 1e39]})", a).find("key 'k'[1]"), std::string::npos);
  double d = 0;
  EXPECT_EQ(read_error(R"({"k": 1e300})", d), "");  // a double holds it
  EXPECT_DOUBLE_EQ(d, 1e300);
}

TEST(JsonNumbers, WrongTypesStayTypeErrorsAndGetCheckedNamesItsWhere) {
  int i = 1;
  EXPECT_NE(read_error(R"({"k": "7"})", i).find("cfg.json: key 'k': wrong type"), std::string::npos);
  std::vector<int> v;
  EXPECT_NE(read_error(R"({"k": [1, "x"]})", v).find("wrong type"), std::string::npos);
  EXPECT_EQ(read_error(R"({"other": 1e300})", i), "");  // a missing key leaves the value
  EXPECT_EQ(i, 1);
  const nlohmann::json j = nlohmann::json::parse(R"([8, 1e20])");
  const std::string e = pd_test::error_of([&] { (void)pd::get_checked<std::vector<int>>(j, "net.json: field 'style_mlp'"); });
  EXPECT_NE(e.find("net.json: field 'style_mlp'[1]: expected an integer"), std::string::npos) << e;
  EXPECT_EQ(pd::get_checked<std::vector<int>>(nlohmann::json::parse("[8, 16]"), "x"), (std::vector<int>{8, 16}));
}
