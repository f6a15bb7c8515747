#include "core/eval/eval_sliders.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <map>

#include "core/body/body.h"
#include "core/drape/drape.h"
#include "core/drape/model_file.h"
#include "core/drape/outfit_sliders.h"
#include "core/garment/dataset_io.h"
#include "core/garment/generate.h"
#include "core/garment/templates.h"
#include "core/util/error.h"
#include "core/util/job.h"
#include "core/util/log.h"
#include "core/util/parallel.h"
#include "core/util/runtime.h"

namespace pd {

namespace {

const char* const kFeatureNames[] = {"length", "hem_width", "looseness", "sleeves"};
constexpr int kNumFeatures = 4;

int feature_of_slider(const std::string& name) {
  if (name == "longer") return 0;
  if (name == "wider") return 1;
  if (name == "looser") return 2;
  if (name == "longer sleeves") return 3;
  throw_error("eval-sliders", "no feature for slider '" + name + "'");
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

// Distance of each point to the nearest body vertex (brute force over a 1-in-2 subset of the
// vertices: 1-2 cm spacing on the default body, well under the features' spread).
std::vector<double> distance_to_body(const std::vector<float>& pts, const std::vector<float>& body) {
  const size_t n = pts.size() / 3, m = body.size() / 3;
  std::vector<double> d(n);
  for (size_t i = 0; i < n; ++i) {
    double best = 1e30;
    for (size_t j = 0; j < m; j += 2) {
      const double dx = pts[3 * i] - body[3 * j], dy = pts[3 * i + 1] - body[3 * j + 1], dz = pts[3 * i + 2] - body[3 * j + 2];
      best = std::min(best, dx * dx + dy * dy + dz * dz);
    }
    d[i] = std::sqrt(best);
  }
  return d;
}

std::array<double, kNumFeatures> garment_features(const std::vector<float>& pts, const std::vector<float>& body) {
  const size_t n = pts.size() / 3;
  std::vector<double> y(n), ax(n);
  for (size_t i = 0; i < n; ++i) {
    y[i] = pts[3 * i + 1];
    ax[i] = std::abs(pts[3 * i]);
  }
  const std::vector<double> dist = distance_to_body(pts, body);
  const double hem = percentile(y, 0.05);
  double hem_sum = 0;
  int hem_n = 0;
  for (size_t i = 0; i < n; ++i)
    if (y[i] <= hem + 0.05) {
      hem_sum += dist[i];
      ++hem_n;
    }
  return {-hem, hem_n ? hem_sum / hem_n : 0.0, percentile(dist, 0.5), percentile(ax, 0.98)};
}

}  // namespace

namespace {

// Which features an outfit class has: those of the slider specs whose parameter keys one of its
// pieces' ranges name in the generator config (a skirt has no sleeves, trousers no looseness).
std::array<bool, kNumFeatures> class_features(const std::string& outfit_class, const nlohmann::json& garment_config) {
  static const std::vector<std::vector<std::string>> keys = {
      {"length", "leg_length"}, {"flare_deg", "width"}, {"looseness", "ease"}, {"sleeve_length"}};
  std::array<bool, kNumFeatures> has{};
  const nlohmann::json& pieces = garment_config.at("pieces");
  size_t b = 0;
  while (b <= outfit_class.size()) {
    size_t e = outfit_class.find('+', b);
    if (e == std::string::npos) e = outfit_class.size();
    const std::string type = outfit_class.substr(b, e - b);
    if (pieces.contains(type))
      for (int k = 0; k < kNumFeatures; ++k)
        for (const auto& key : keys[k])
          if (pieces[type].contains(key)) has[k] = true;
    b = e + 1;
  }
  return has;
}

struct SliderMeasure {
  const OutfitSlider* slider = nullptr;
  std::array<bool, kNumFeatures> has{};
  std::array<double, kNumFeatures> change_m{}, change_sd{};
  double own_sd = 0, largest_other_sd = 0, selectivity = 0;
  int codes = 0;
};

// Measures `todo` on the training codes of each slider's class whose index within the class is
// even (half 0) or odd (half 1), at most `per_class` of them, evenly spread: the features'
// change from -amount to +amount, in units of their spread over those codes.
std::vector<SliderMeasure> measure_sliders(const Draper& draper, const Body& body,
                                           const std::vector<const OutfitSlider*>& todo, int half, int per_class,
                                           double amount, const nlohmann::json& garment_config, JobContext* ctx) {
  const int K = draper.num_training_codes();
  std::map<std::string, std::vector<int>> members;
  for (int i = 0; i < K; ++i) members[draper.training_class(i)].push_back(i);
  const BodyParams rest{};
  const PosedBody posed = body.pose(rest);
  const std::vector<float> body_points = body.drape_points(posed);
  auto features_of = [&](const std::vector<float>& z) {
    const std::vector<float> pts = draper.drape(z, body_points, {rest.pose[0], rest.pose[1], rest.pose[2]});
    for (float v : pts)
      if (!std::isfinite(v)) throw_error("eval-sliders", "the draping network produced NaN or infinite points");
    return garment_features(pts, posed.vertices);
  };
  std::map<std::string, std::vector<int>> picks;
  std::map<std::string, std::array<double, kNumFeatures>> sd_of;
  std::vector<SliderMeasure> out;
  long step = 0;
  for (const OutfitSlider* sl : todo) {
    if (ctx) ctx->check_cancelled();
    const std::string& cls = sl->outfit_class;
    if (!picks.count(cls)) {
      std::vector<int> pool;
      const std::vector<int>& m = members[cls];
      for (size_t t = half; t < m.size(); t += 2) pool.push_back(m[t]);
      std::vector<int> pick;
      const int n = std::min<int>(per_class, static_cast<int>(pool.size()));
      for (int t = 0; t < n; ++t) pick.push_back(pool[static_cast<size_t>(t) * pool.size() / n]);
      picks[cls] = pick;
      std::vector<std::array<double, kNumFeatures>> base;
      for (int i : pick) base.push_back(features_of(draper.training_code(i)));
      std::array<double, kNumFeatures> mean{}, sd{};
      for (const auto& f : base)
        for (int k = 0; k < kNumFeatures; ++k) mean[k] += f[k] / base.size();
      for (const auto& f : base)
        for (int k = 0; k < kNumFeatures; ++k)
          sd[k] += (f[k] - mean[k]) * (f[k] - mean[k]) / std::max<size_t>(1, base.size() - 1);
      for (int k = 0; k < kNumFeatures; ++k) sd[k] = std::max(std::sqrt(sd[k]), 1e-3);  // 1 mm floor
      sd_of[cls] = sd;
    }
    const std::vector<int>& pick = picks[cls];
    if (pick.size() < 2) continue;
    SliderMeasure r;
    r.slider = sl;
    r.codes = static_cast<int>(pick.size());
    r.has = class_features(cls, garment_config);
    for (int i : pick) {
      const std::vector<float> z = draper.training_code(i);
      const auto lo = features_of(apply_outfit_slider(z, *sl, -amount));
      const auto hi = features_of(apply_outfit_slider(z, *sl, +amount));
      for (int k = 0; k < kNumFeatures; ++k) r.change_m[k] += (hi[k] - lo[k]) / pick.size();
    }
    const int own = feature_of_slider(sl->name);
    for (int k = 0; k < kNumFeatures; ++k) {
      r.change_sd[k] = r.change_m[k] / sd_of[cls][k];
      if (k != own && r.has[k]) r.largest_other_sd = std::max(r.largest_other_sd, std::abs(r.change_sd[k]));
    }
    r.own_sd = r.change_sd[own];
    r.selectivity = r.largest_other_sd > 0 ? r.own_sd / r.largest_other_sd : (r.own_sd > 0 ? 1e9 : 0.0);
    out.push_back(r);
    if (ctx) ctx->report(++step, static_cast<long>(todo.size()), 0.0, sl->name + " / " + cls);
  }
  return out;
}

nlohmann::json measure_json(const SliderMeasure& r) {
  nlohmann::json change_m, change_sd;
  for (int k = 0; k < kNumFeatures; ++k)
    if (r.has[k]) {
      change_m[kFeatureNames[k]] = r.change_m[k];
      change_sd[kFeatureNames[k]] = r.change_sd[k];
    }
  return {{"name", r.slider->name},
          {"class", r.slider->outfit_class},
          {"parameter", r.slider->parameter},
          {"r2_heldout", r.slider->r2_heldout},
          {"feature", kFeatureNames[feature_of_slider(r.slider->name)]},
          {"codes", r.codes},
          {"change_m", change_m},
          {"change_sd", change_sd},
          {"own_sd", r.own_sd},
          {"largest_other_sd", r.largest_other_sd},
          {"selectivity", std::min(r.selectivity, 1e3)}};
}

}  // namespace

nlohmann::json recorded_outfit_params(const std::string& data, const std::string& id) {
  const OutfitData od = read_outfit(data, id, /*with_points=*/false, /*with_vertices=*/false);
  nlohmann::json p = nlohmann::json::parse(od.params_json, nullptr, /*allow_exceptions=*/false);
  if (!p.is_object()) throw_error(data + "/" + id + "/outfit.json", "field 'params': expected a JSON object");
  p.erase("sequence");
  p["class"] = od.garment_class;
  return p;
}

nlohmann::json make_outfit_sliders(const MakeSlidersOptions& opt, JobContext* ctx) {
  if (opt.out.empty()) throw_error("make-sliders", "--out is required");
  const std::string model_path = opt.model.empty() ? default_drape_model_path() : opt.model;
  const DrapeModel model = load_drape_model(model_path, opt.body);
  const int K = static_cast<int>(model.outfit_ids.size());
  const int d = static_cast<int>(model.codes.size(1));
  if (K == 0) throw_error(model_path, "the model stores no training outfits");
  GarmentGenerator gen(opt.garment_config, opt.body);
  const uint64_t eff = split_seed(opt.seed, opt.split);
  std::vector<nlohmann::json> params(K);
  std::vector<int> index(K);
  for (int i = 0; i < K; ++i) {
    try {
      index[i] = std::stoi(model.outfit_ids[i]);
    } catch (const std::exception&) {
      throw_error(model_path, "outfit id '" + model.outfit_ids[i] + "' is not a make-garments index");
    }
  }
  std::atomic<int> done{0};
  run_parallel_tasks(
      K, runtime_threads(),
      [&](int i) {
        params[i] = opt.data.empty() ? gen.outfit_params(eff, index[i]) : recorded_outfit_params(opt.data, model.outfit_ids[i]);
        const int k = ++done;
        if (ctx && k % 50 == 0) ctx->report(k, K, 0.0, "outfit parameters");
      },
      ctx);
  int agree = 0;
  for (int i = 0; i < K; ++i) agree += params[i].value("class", std::string()) == model.outfit_classes[i];
  if (agree < K - K / 100) {
    const std::string which =
        opt.data.empty() ? " regenerated outfits have another class than the model's: the training set was not made with "
                           "--seed " + std::to_string(opt.seed) + " --split " + opt.split + " and this garment config"
                         : " outfits of " + opt.data + " have another class than the model's: it is not the model's training set";
    throw_error(model_path, std::to_string(K - agree) + " of " + std::to_string(K) + which);
  }
  const torch::Tensor c = model.codes.contiguous().to(torch::kFloat32);
  std::vector<float> codes(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  OutfitSliders fitted =
      fit_outfit_sliders(codes, d, model.outfit_classes, params, gen.config, opt.min_samples, opt.min_r2_heldout);
  // Keep the sliders that, draped, move the garment feature they name more than any other of
  // the class's features (measured on the even half of each class's codes; eval-sliders checks
  // the odd half).
  Body body(opt.body.empty() ? default_body_path() : opt.body);
  Draper draper;
  draper.load(model_path, opt.body.empty() ? default_body_path() : opt.body);
  std::vector<const OutfitSlider*> todo;
  for (const auto& s : fitted.sliders) todo.push_back(&s);
  const std::vector<SliderMeasure> measured =
      measure_sliders(draper, body, todo, 0, opt.validate_codes, opt.validate_amount, gen.config, ctx);
  OutfitSliders sliders;
  sliders.codes_fingerprint = fitted.codes_fingerprint;
  sliders.code_dim = fitted.code_dim;
  nlohmann::json dropped = nlohmann::json::array();
  for (const auto& r : measured) {
    if (r.selectivity > 1.0)
      sliders.sliders.push_back(*r.slider);
    else
      dropped.push_back(measure_json(r));
  }
  save_outfit_sliders(opt.out, sliders);
  nlohmann::json out;
  out["model"] = model_path;
  out["outfits"] = K;
  out["class_agreement"] = agree;
  out["fitted"] = static_cast<int>(fitted.sliders.size());
  out["kept"] = static_cast<int>(sliders.sliders.size());
  out["sliders"] = nlohmann::json::array();
  for (const auto& r : measured)
    if (r.selectivity > 1.0) out["sliders"].push_back(measure_json(r));
  out["dropped_not_selective"] = dropped;
  return out;
}

nlohmann::json eval_outfit_sliders(const EvalSlidersOptions& opt, JobContext* ctx) {
  if (opt.codes_per_class < 2) throw_error("eval-sliders --codes", "expected at least 2 codes per class");
  if (!(opt.amount > 0 && opt.amount <= 2)) throw_error("eval-sliders --amount", "expected 0 < amount <= 2");
  if (opt.half != 0 && opt.half != 1) throw_error("eval-sliders --half", "expected 0 (even codes) or 1 (odd codes)");
  const std::string body_path = opt.body.empty() ? default_body_path() : opt.body;
  Body body(body_path);
  Draper draper;
  draper.load(opt.model, body_path);
  const std::vector<float> codes = draper.training_codes();
  const std::string sliders_path = opt.sliders.empty() ? default_outfit_sliders_path() : opt.sliders;
  const OutfitSliders sliders = load_outfit_sliders(sliders_path, outfit_codes_fingerprint(codes));
  std::vector<const OutfitSlider*> todo;
  for (const auto& s : sliders.sliders)
    if (opt.only_class.empty() || s.outfit_class == opt.only_class) todo.push_back(&s);
  if (todo.empty()) throw_error(sliders_path, "no slider for class '" + opt.only_class + "'");
  const std::vector<SliderMeasure> m = measure_sliders(draper, body, todo, opt.half, opt.codes_per_class, opt.amount,
                                                       load_garment_config(opt.garment_config), ctx);
  nlohmann::json out;
  out["amount"] = opt.amount;
  out["codes_per_class"] = opt.codes_per_class;
  out["half"] = opt.half;
  out["features"] = std::vector<std::string>(kFeatureNames, kFeatureNames + kNumFeatures);
  out["sliders"] = nlohmann::json::array();
  int selective = 0;
  for (const auto& r : m) {
    out["sliders"].push_back(measure_json(r));
    selective += r.selectivity > 1.0;
  }
  out["selective"] = selective;
  out["measured"] = static_cast<int>(m.size());
  return out;
}

}  // namespace pd
