// eval-appearance (see eval_appearance.h).
#include "core/eval/eval_appearance.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <unistd.h>

#include "core/util/error.h"
#include "core/util/log.h"

namespace pd {

namespace {

nlohmann::json scores_json(const FrameScores& s) {
  return {{"ssim", s.ssim}, {"ms_ssim", s.ms_ssim}, {"psnr", s.psnr}, {"frames", s.frames}};
}

// Running means of the scores per key.
struct Means {
  std::map<std::string, std::map<std::string, std::pair<double, int>>> sums;  // key -> metric -> (sum, n)
  void add(const std::string& key, const nlohmann::json& s) {
    for (auto it = s.begin(); it != s.end(); ++it)
      if (it.key() != "frames" && it->is_number()) {
        auto& e = sums[key][it.key()];
        e.first += it->get<double>();
        e.second += 1;
      }
  }
  nlohmann::json get(const std::string& key) const {
    nlohmann::json j = nlohmann::json::object();
    auto it = sums.find(key);
    if (it == sums.end()) return j;
    for (const auto& [m, e] : it->second) j[m] = e.first / e.second;
    j["captures"] = it->second.begin()->second.second;
    return j;
  }
};

}  // namespace

nlohmann::json eval_appearance(const EvalAppearanceOptions& o, JobContext* ctx) {
  if (o.captures.empty()) throw_error("--captures", "no capture folder given");
  namespace fs = std::filesystem;
  const bool temp = o.work_dir.empty();
  const fs::path work = temp ? fs::temp_directory_path() / ("pointdrape-eval-appearance-" + std::to_string(::getpid()))
                             : fs::path(o.work_dir);
  fs::create_directories(work);
  const std::string body_path = o.train.body_path.empty() ? default_body_path() : o.train.body_path;
  Body body(body_path);

  nlohmann::json per_capture = nlohmann::json::array();
  Means means;
  std::vector<std::string> methods{"ours"};
  if (o.baseline) methods.push_back("baseline");
  for (size_t c = 0; c < o.captures.size(); ++c) {
    const std::string& dir = o.captures[c];
    const std::string name = fs::path(dir).filename().string();
    nlohmann::json entry = {{"capture", name}};
    std::string cls;
    for (const std::string& method : methods) {
      CaptureTrainOptions t = o.train;
      t.captures = {dir};
      t.baseline = method == "baseline";
      t.prior = false;
      t.out = (work / (name + "_" + method + ".pt")).string();
      log_info("eval-appearance: ", name, " (", method, ")");
      CaptureTrainResult r = capture_appearance(t, ctx);
      const PreparedCapture& pc = r.prepared;
      cls = pc.capture.info.value("outfit_class", "unknown");
      r.appearance.renderer->eval();
      nlohmann::json m = {
          {"heldout_camera", scores_json(score_frames(r.appearance, body, pc, split_frames(pc.capture, {"heldout_camera"})))},
          {"heldout_pose", scores_json(score_frames(r.appearance, body, pc, split_frames(pc.capture, {"heldout_pose"})))}};
      FrameScores all = score_frames(r.appearance, body, pc, split_frames(pc.capture, {"heldout_camera", "heldout_pose"}));
      m["heldout"] = scores_json(all);
      // The same scores on 8 of the training frames: how well the capture fits what it saw, which
      // bounds what the held-out frames can reach.
      std::vector<size_t> train = split_frames(pc.capture, {"train"}), seen;
      for (size_t k = 0; k < std::min<size_t>(8, train.size()); ++k) seen.push_back(train[k * train.size() / std::min<size_t>(8, train.size())]);
      if (!seen.empty()) m["train"] = scores_json(score_frames(r.appearance, body, pc, seen));
      auto slow = split_frames(pc.capture, {"slow"});
      if (slow.size() >= 2) m["flicker"] = flicker_ratio(r.appearance, body, pc, slow);
      m["code_mask_iou"] = r.appearance.capture.value("code_mask_iou", 0.0);
      m["train_seconds"] = r.appearance.training.value("seconds", 0.0);
      nlohmann::json flat = m["heldout"];
      if (m.contains("flicker")) flat["flicker"] = m["flicker"];
      means.add(method, flat);
      means.add(method + "/" + cls, flat);
      entry[method] = m;
    }
    entry["outfit_class"] = cls;
    per_capture.push_back(entry);
  }
  nlohmann::json out = {{"captures", per_capture}, {"body", o.train.body_mode}};
  std::set<std::string> classes;
  for (const auto& e : per_capture) classes.insert(e["outfit_class"].get<std::string>());
  for (const std::string& method : methods) {
    out[method] = means.get(method);
    for (const auto& cls : classes) out["per_class"][cls][method] = means.get(method + "/" + cls);
  }
  if (o.baseline) {
    out["ssim_gain"] = out["ours"].value("ssim", 0.0) - out["baseline"].value("ssim", 0.0);
    for (const auto& cls : classes)
      out["per_class"][cls]["ssim_gain"] =
          out["per_class"][cls]["ours"].value("ssim", 0.0) - out["per_class"][cls]["baseline"].value("ssim", 0.0);
  }
  if (temp) fs::remove_all(work);
  return out;
}

}  // namespace pd
