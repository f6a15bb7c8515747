// Limits on body parameters (see body_params_check.h).
#include "core/fit/body_params_check.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "core/util/error.h"

namespace pd {

namespace {

struct Field {
  const char* name;
  float* values;
  size_t count;
  float limit;
  const char* unit;
};

std::array<Field, 3> fields_of(BodyParams& p) {
  return {Field{"betas", p.betas.data(), p.betas.size(), kMaxAbsBeta, " (standard deviations)"},
          Field{"pose", p.pose.data(), p.pose.size(), kMaxAbsPoseRad, " rad"},
          Field{"trans", p.trans.data(), p.trans.size(), kMaxAbsTransM, " m"}};
}

std::string number(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", static_cast<double>(v));
  return buf;
}

}  // namespace

void check_body_params(const BodyParams& params, const std::string& where) {
  BodyParams p = params;
  for (const Field& f : fields_of(p))
    for (size_t i = 0; i < f.count; ++i)
      if (!std::isfinite(f.values[i]) || std::abs(f.values[i]) > f.limit)
        throw_error(where + ": " + f.name + "[" + std::to_string(i) + "]",
                    "expected a finite number within +-" + number(f.limit) + f.unit + ", got " + number(f.values[i]));
}

std::string clamp_body_params(BodyParams& params) {
  std::string changed;
  for (const Field& f : fields_of(params))
    for (size_t i = 0; i < f.count; ++i) {
      float& v = f.values[i];
      if (std::isfinite(v) && std::abs(v) <= f.limit) continue;
      const float to = std::isfinite(v) ? std::clamp(v, -f.limit, f.limit) : 0.0f;
      changed += (changed.empty() ? "" : ", ") + std::string(f.name) + "[" + std::to_string(i) + "] " + number(v) +
                 " -> " + number(to);
      v = to;
    }
  return changed;
}

}  // namespace pd
