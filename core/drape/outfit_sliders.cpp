#include "core/drape/outfit_sliders.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/hash.h"
#include "core/util/json.h"

namespace pd {

namespace {

struct SliderSpec {
  std::string name;
  std::vector<std::string> keys;  // parameter keys, first present wins
  bool bottom_first;              // two-piece outfits: the lower piece's parameter first
};

const std::vector<SliderSpec>& slider_specs() {
  static const std::vector<SliderSpec> specs = {
      {"longer", {"length", "leg_length"}, true},
      {"wider", {"flare_deg", "width"}, true},
      {"looser", {"looseness", "ease"}, false},
      {"longer sleeves", {"sleeve_length"}, false},
  };
  return specs;
}

// [min, max] of a numeric range, or the union of the ranges keyed by a style.
bool config_range(const nlohmann::json& r, double& lo, double& hi) {
  if (r.is_array() && r.size() == 2 && r[0].is_number() && r[1].is_number()) {
    lo = r[0].get<double>();
    hi = r[1].get<double>();
    return true;
  }
  if (!r.is_object()) return false;
  lo = std::numeric_limits<double>::infinity();
  hi = -lo;
  for (const auto& v : r) {
    double a, b;
    if (!config_range(v, a, b)) return false;
    lo = std::min(lo, a);
    hi = std::max(hi, b);
  }
  return lo <= hi;
}

// Ridge least squares y ~ X w + b over the rows in `rows` (the intercept unpenalised);
// returns w (d values) and b. Normal equations, Cholesky in double.
void ridge_fit(const std::vector<float>& X, int d, const std::vector<double>& y, const std::vector<int>& rows,
               double ridge, std::vector<double>& w, double& b) {
  const int n = d + 1;
  std::vector<double> A(n * n, 0.0), r(n, 0.0);
  for (int i : rows) {
    double x[64];
    for (int k = 0; k < d; ++k) x[k] = X[static_cast<size_t>(i) * d + k];
    x[d] = 1.0;
    for (int a = 0; a < n; ++a) {
      r[a] += x[a] * y[i];
      for (int c = 0; c < n; ++c) A[a * n + c] += x[a] * x[c];
    }
  }
  for (int k = 0; k < d; ++k) A[k * n + k] += ridge * static_cast<double>(rows.size());
  A[d * n + d] += 1e-12;
  // Cholesky A = L L^T (A is symmetric positive definite with the ridge).
  std::vector<double> L(n * n, 0.0);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j <= i; ++j) {
      double s = A[i * n + j];
      for (int k = 0; k < j; ++k) s -= L[i * n + k] * L[j * n + k];
      if (i == j) {
        if (!(s > 0)) throw_error("outfit sliders", "singular regression (codes all equal?)");
        L[i * n + i] = std::sqrt(s);
      } else {
        L[i * n + j] = s / L[j * n + j];
      }
    }
  std::vector<double> z(n), sol(n);
  for (int i = 0; i < n; ++i) {
    double s = r[i];
    for (int k = 0; k < i; ++k) s -= L[i * n + k] * z[k];
    z[i] = s / L[i * n + i];
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = z[i];
    for (int k = i + 1; k < n; ++k) s -= L[k * n + i] * sol[k];
    sol[i] = s / L[i * n + i];
  }
  w.assign(sol.begin(), sol.begin() + d);
  b = sol[d];
}

double r_squared(const std::vector<float>& X, int d, const std::vector<double>& y, const std::vector<int>& rows,
                 const std::vector<double>& w, double b) {
  double mean = 0;
  for (int i : rows) mean += y[i];
  mean /= std::max<size_t>(1, rows.size());
  double ss_res = 0, ss_tot = 0;
  for (int i : rows) {
    double p = b;
    for (int k = 0; k < d; ++k) p += w[k] * X[static_cast<size_t>(i) * d + k];
    ss_res += (y[i] - p) * (y[i] - p);
    ss_tot += (y[i] - mean) * (y[i] - mean);
  }
  return ss_tot > 0 ? 1.0 - ss_res / ss_tot : 0.0;
}

// The value of `key` of the piece chosen for `spec` (bottom or top piece first); false when
// the outfit has no such parameter.
bool slider_parameter(const nlohmann::json& params, const SliderSpec& spec, std::string& name, double& value) {
  if (!params.contains("pieces") || !params["pieces"].is_array()) return false;
  const nlohmann::json& pieces = params["pieces"];
  const int n = static_cast<int>(pieces.size());
  for (int t = 0; t < n; ++t) {
    const nlohmann::json& p = pieces[spec.bottom_first ? n - 1 - t : t];
    for (const auto& key : spec.keys)
      if (p.contains(key) && p[key].is_number()) {
        name = p.value("type", std::string("?")) + "." + key;
        value = p[key].get<double>();
        return true;
      }
  }
  return false;
}

}  // namespace

const std::vector<std::string>& outfit_slider_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& s : slider_specs()) v.push_back(s.name);
    return v;
  }();
  return names;
}

const OutfitSlider* OutfitSliders::find(const std::string& name, const std::string& outfit_class) const {
  for (const auto& s : sliders)
    if (s.name == name && s.outfit_class == outfit_class) return &s;
  return nullptr;
}

std::string outfit_codes_fingerprint(const std::vector<float>& codes) {
  return fnv1a64_hex(codes.data(), codes.size() * sizeof(float));
}

OutfitSliders fit_outfit_sliders(const std::vector<float>& codes, int code_dim, const std::vector<std::string>& classes,
                                 const std::vector<nlohmann::json>& params, const nlohmann::json& garment_config,
                                 int min_samples, double min_r2_heldout, double ridge) {
  if (code_dim < 1 || code_dim > 63 || codes.size() % code_dim != 0)
    throw_error("outfit sliders", "codes must be K x code_dim (1 <= code_dim <= 63)");
  const size_t K = codes.size() / code_dim;
  if (classes.size() != K || params.size() != K)
    throw_error("outfit sliders", std::to_string(K) + " codes but " + std::to_string(classes.size()) + " classes and " +
                                      std::to_string(params.size()) + " parameter sets");
  for (float v : codes)
    if (!std::isfinite(v)) throw_error("outfit sliders", "the model's codes contain NaN or infinite values");
  OutfitSliders out;
  out.codes_fingerprint = outfit_codes_fingerprint(codes);
  out.code_dim = code_dim;
  // The network sees codes projected into the unit ball: regress on those.
  std::vector<float> projected = codes;
  for (size_t i = 0; i < K; ++i) {
    double n2 = 0;
    for (int k = 0; k < code_dim; ++k) n2 += static_cast<double>(codes[i * code_dim + k]) * codes[i * code_dim + k];
    if (n2 > 1.0)
      for (int k = 0; k < code_dim; ++k) projected[i * code_dim + k] = static_cast<float>(codes[i * code_dim + k] / std::sqrt(n2));
  }
  std::map<std::string, std::vector<int>> by_class;
  for (size_t i = 0; i < K; ++i) by_class[classes[i]].push_back(static_cast<int>(i));
  const nlohmann::json& piece_ranges = garment_config.at("pieces");
  for (const auto& spec : slider_specs()) {
    for (const auto& [cls, members] : by_class) {
      std::vector<int> rows;
      std::vector<double> y(K, 0.0);
      std::string parameter;
      for (int i : members) {
        std::string pname;
        double v;
        if (!slider_parameter(params[i], spec, pname, v)) continue;
        if (!parameter.empty() && pname != parameter) continue;  // a class has one layout
        parameter = pname;
        y[i] = v;
        rows.push_back(i);
      }
      if (static_cast<int>(rows.size()) < min_samples) continue;
      double mean = 0, var = 0;
      for (int i : rows) mean += y[i];
      mean /= rows.size();
      for (int i : rows) var += (y[i] - mean) * (y[i] - mean);
      if (var / rows.size() < 1e-12) continue;  // constant (e.g. sleeveless only)
      const std::string type = parameter.substr(0, parameter.find('.'));
      const std::string key = parameter.substr(parameter.find('.') + 1);
      double lo = 0, hi = 0;
      if (!piece_ranges.contains(type) || !piece_ranges[type].contains(key) ||
          !config_range(piece_ranges[type][key], lo, hi) || !(hi > lo))
        continue;
      std::vector<double> w;
      double b;
      ridge_fit(projected, code_dim, y, rows, ridge, w, b);
      double wn2 = 0;
      for (double v : w) wn2 += v * v;
      if (!(wn2 > 1e-18)) continue;
      OutfitSlider s;
      s.name = spec.name;
      s.outfit_class = cls;
      s.parameter = parameter;
      s.per_unit = 0.5 * (hi - lo);
      s.samples = static_cast<int>(rows.size());
      s.r2 = r_squared(projected, code_dim, y, rows, w, b);
      // Held out: fit without every 5th outfit, score on those.
      std::vector<int> fit_rows, test_rows;
      for (size_t t = 0; t < rows.size(); ++t) (t % 5 == 4 ? test_rows : fit_rows).push_back(rows[t]);
      std::vector<double> w2;
      double b2;
      ridge_fit(projected, code_dim, y, fit_rows, ridge, w2, b2);
      s.r2_heldout = r_squared(projected, code_dim, y, test_rows, w2, b2);
      if (s.r2_heldout < min_r2_heldout) continue;
      s.direction.resize(code_dim);
      for (int k = 0; k < code_dim; ++k) s.direction[k] = static_cast<float>(s.per_unit * w[k] / wn2);
      out.sliders.push_back(std::move(s));
    }
  }
  return out;
}

std::vector<float> apply_outfit_slider(const std::vector<float>& code, const OutfitSlider& slider, double amount) {
  if (code.size() != slider.direction.size())
    throw_error("outfit slider '" + slider.name + "'", "code has " + std::to_string(code.size()) +
                                                          " numbers, the slider " + std::to_string(slider.direction.size()));
  if (!std::isfinite(amount)) throw_error("outfit slider '" + slider.name + "'", "amount must be finite");
  std::vector<float> z(code.size());
  for (size_t k = 0; k < z.size(); ++k) z[k] = static_cast<float>(code[k] + amount * slider.direction[k]);
  return project_to_unit_ball(std::move(z));
}

std::vector<float> project_to_unit_ball(std::vector<float> z) {
  double n2 = 0;
  for (float v : z) n2 += static_cast<double>(v) * v;
  if (n2 > 1.0) {
    const float s = static_cast<float>(1.0 / std::sqrt(n2));
    for (float& v : z) v *= s;
  }
  return z;
}

std::string nearest_outfit_class(const std::vector<float>& codes, const std::vector<std::string>& classes,
                                 const std::vector<float>& code, int k) {
  const size_t d = code.size();
  if (d == 0 || codes.size() != classes.size() * d || classes.empty())
    throw_error("nearest outfit class", "codes must be K x " + std::to_string(d) + " with K classes");
  std::vector<std::pair<double, int>> dist(classes.size());
  for (size_t i = 0; i < classes.size(); ++i) {
    double s = 0;
    for (size_t j = 0; j < d; ++j) {
      const double e = codes[i * d + j] - code[j];
      s += e * e;
    }
    dist[i] = {s, static_cast<int>(i)};
  }
  k = std::clamp(k, 1, static_cast<int>(dist.size()));
  std::partial_sort(dist.begin(), dist.begin() + k, dist.end());
  std::map<std::string, int> votes;
  int best = 0;
  for (int i = 0; i < k; ++i) best = std::max(best, ++votes[classes[dist[i].second]]);
  for (int i = 0; i < k; ++i)  // the nearest among the classes with the most votes
    if (votes[classes[dist[i].second]] == best) return classes[dist[i].second];
  return classes[dist[0].second];
}

nlohmann::json outfit_sliders_to_json(const OutfitSliders& s) {
  nlohmann::json j;
  j["version"] = 1;
  j["format"] = "pointdrape-outfit-sliders";
  j["codes_fingerprint"] = s.codes_fingerprint;
  j["code_dim"] = s.code_dim;
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& o : s.sliders)
    arr.push_back({{"name", o.name},
                   {"class", o.outfit_class},
                   {"parameter", o.parameter},
                   {"per_unit", o.per_unit},
                   {"r2", o.r2},
                   {"r2_heldout", o.r2_heldout},
                   {"samples", o.samples},
                   {"direction", o.direction}});
  j["sliders"] = arr;
  return j;
}

OutfitSliders outfit_sliders_from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw_error(where, "expected a JSON object");
  check_config_version(j, where);
  OutfitSliders s;
  try {
    s.codes_fingerprint = j.at("codes_fingerprint").get<std::string>();
    s.code_dim = j.at("code_dim").get<int>();
  } catch (const nlohmann::json::exception&) {
    throw_error(where, "expected \"codes_fingerprint\" (string) and \"code_dim\" (integer)");
  }
  if (s.code_dim < 1 || s.code_dim > 63) throw_error(where + ": code_dim", "expected 1..63");
  if (!j.contains("sliders") || !j["sliders"].is_array()) throw_error(where + ": sliders", "expected an array");
  const auto& names = outfit_slider_names();
  for (size_t i = 0; i < j["sliders"].size(); ++i) {
    const nlohmann::json& e = j["sliders"][i];
    const std::string at = where + ": sliders[" + std::to_string(i) + "]";
    OutfitSlider o;
    try {
      o.name = e.at("name").get<std::string>();
      o.outfit_class = e.at("class").get<std::string>();
      o.parameter = e.at("parameter").get<std::string>();
      o.per_unit = e.at("per_unit").get<double>();
      o.r2 = e.value("r2", 0.0);
      o.r2_heldout = e.value("r2_heldout", 0.0);
      o.samples = e.value("samples", 0);
      o.direction = e.at("direction").get<std::vector<float>>();
    } catch (const nlohmann::json::exception&) {
      throw_error(at, "expected name, class, parameter (strings), per_unit (number), direction (numbers)");
    }
    if (std::find(names.begin(), names.end(), o.name) == names.end())
      throw_error(at + ".name", "unknown slider '" + o.name + "'");
    if (static_cast<int>(o.direction.size()) != s.code_dim)
      throw_error(at + ".direction", "expected " + std::to_string(s.code_dim) + " numbers, got " +
                                         std::to_string(o.direction.size()));
    for (float v : o.direction)
      if (!std::isfinite(v)) throw_error(at + ".direction", "contains NaN or infinite values");
    if (!std::isfinite(o.per_unit)) throw_error(at + ".per_unit", "expected a finite number");
    s.sliders.push_back(std::move(o));
  }
  return s;
}

void save_outfit_sliders(const std::string& path, const OutfitSliders& sliders) {
  write_file_atomic(path, outfit_sliders_to_json(sliders).dump(1) + "\n");
}

OutfitSliders load_outfit_sliders(const std::string& path, const std::string& codes_fingerprint) {
  OutfitSliders s = outfit_sliders_from_json(parse_json(read_file(path), path), path);
  if (!codes_fingerprint.empty() && s.codes_fingerprint != codes_fingerprint)
    throw_error(path, "these sliders were fitted to another draping model's codes (fingerprint " + s.codes_fingerprint +
                          ", the model's " + codes_fingerprint + "); run `pointdrape make-sliders` for this model");
  return s;
}

std::string default_outfit_sliders_path() { return asset_path("models/outfit_sliders.json"); }

}  // namespace pd
