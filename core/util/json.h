// JSON helpers shared by every config/session reader: parse with an error that
// names the file, and optional typed keys whose wrong type names the key.
#pragma once
#include <string>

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

// Sets `value` from j[key] when the key exists; a wrong type is a pd::Error naming the key.
template <class T>
void read_opt(const nlohmann::json& j, const char* key, T& value, const std::string& where) {
  if (!j.contains(key)) return;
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
