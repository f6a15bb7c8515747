// JSON helpers shared by every config/session reader: parse with an error that
// names the file, and optional typed keys whose wrong type names the key.
#pragma once
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/util/error.h"

namespace pd {

// Parses `text`; a syntax error is pd::Error("<where>: not valid JSON: ...").
inline nlohmann::json parse_json(const std::string& text, const std::string& where) {
  try {
    return nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw_error(where, std::string("not valid JSON: ") + e.what());
  }
}

namespace json_detail {
template <class T>
struct is_vector : std::false_type {};
template <class T, class A>
struct is_vector<std::vector<T, A>> : std::true_type {};
template <class T>
struct is_array : std::false_type {};
template <class T, size_t N>
struct is_array<std::array<T, N>> : std::true_type {};
}  // namespace json_detail

// Checks that every number nlohmann's get<T>() would convert fits T: nlohmann casts a JSON number
// to the requested type unchecked, and a float out of an integer's or a float's range is undefined
// behaviour (a config with "filters": [3.3e+123] was; an integer beyond the type wrapped silently).
// Integer types take integers, or floats with no fraction, within their range; float takes finite
// values up to FLT_MAX. `where` names the key (an array element adds its index: "key 'filters'[1]").
// Values of other JSON types are left to get<T>(), which throws a type error for them.
template <class T>
void check_json_number_fits(const nlohmann::json& v, const std::string& where) {
  if constexpr (std::is_same_v<T, bool>) {
    return;
  } else if constexpr (std::is_integral_v<T>) {
    if (!v.is_number()) return;
    using L = std::numeric_limits<T>;
    const std::string range = "expected an integer from " + std::to_string(L::min()) + " to " + std::to_string(L::max());
    if (v.is_number_unsigned()) {
      if (v.get<unsigned long long>() > static_cast<unsigned long long>(L::max())) throw_error(where, range + ", got " + v.dump());
    } else if (v.is_number_integer()) {
      const long long x = v.get<long long>();
      if ((L::is_signed && x < static_cast<long long>(L::min())) || (!L::is_signed && x < 0) ||
          (x > 0 && static_cast<unsigned long long>(x) > static_cast<unsigned long long>(L::max())))
        throw_error(where, range + ", got " + v.dump());
    } else {
      const double d = v.get<double>();
      // L::max() + 1 is a power of two, exact as a double; so is L::min() (0 or -2^k).
      const double lo = static_cast<double>(L::min()), hi = static_cast<double>(L::max() / 2 + 1) * 2.0;
      if (!std::isfinite(d) || d < lo || d >= hi) throw_error(where, range + ", got " + v.dump());
      if (d != std::trunc(d)) throw_error(where, "expected an integer, got " + v.dump());
    }
  } else if constexpr (std::is_floating_point_v<T>) {
    if (!v.is_number_float()) return;  // every 64-bit integer fits a float's range
    const double d = v.get<double>();
    if (std::isfinite(d) && std::abs(d) > static_cast<double>(std::numeric_limits<T>::max()))
      throw_error(where, "expected a number of magnitude up to " + std::to_string(std::numeric_limits<T>::max()) +
                             ", got " + v.dump());
  } else if constexpr (json_detail::is_vector<T>::value || json_detail::is_array<T>::value) {
    if (!v.is_array()) return;
    for (size_t i = 0; i < v.size(); ++i)
      check_json_number_fits<typename T::value_type>(v[i], where + "[" + std::to_string(i) + "]");
  }
}

// j.get<T>() with the numbers checked first (check_json_number_fits): an out-of-range number is a
// pd::Error naming `where`, a wrong type a pd::Error "wrong type: ..." naming it.
template <class T>
T get_checked(const nlohmann::json& j, const std::string& where) {
  check_json_number_fits<T>(j, where);
  try {
    return j.get<T>();
  } catch (const std::exception& e) {
    throw_error(where, std::string("wrong type: ") + e.what());
  }
}

// Sets `value` from j[key] when the key exists; a wrong type or an out-of-range number is a
// pd::Error naming the key ("<where>: key 'filters'[1]" for an array's element).
template <class T>
void read_opt(const nlohmann::json& j, const char* key, T& value, const std::string& where) {
  if (!j.contains(key)) return;
  check_json_number_fits<T>(j.at(key), where + ": key '" + key + "'");
  try {
    value = j.at(key).get<T>();
  } catch (const std::exception& e) {
    throw_error(where + ": key '" + key + "'", std::string("wrong type: ") + e.what());
  }
}

// Every config file (assets/configs, assets/poses) carries "version": 1. A config without the key
// is read as version 1 (configs written before the key, and those stored inside model files);
// any other value is a pd::Error naming the file, so a config of a newer format is never misread.
constexpr int kConfigVersion = 1;
inline void check_config_version(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw_error(where, "expected a JSON object");
  if (!j.contains("version")) return;
  const nlohmann::json& v = j.at("version");
  if (!v.is_number_integer() || v.get<long long>() != kConfigVersion)
    throw_error(where + ": key 'version'", "expected " + std::to_string(kConfigVersion) +
                                               " (the config format this build reads), got " + v.dump());
}

}  // namespace pd
