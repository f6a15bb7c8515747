#include "core/fit/outfit_drape.h"

#include <filesystem>

#include "core/body/body_model.h"
#include "core/drape/model_file.h"
#include "core/drape/network.h"
#include "core/fit/body_params_check.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/log.h"

namespace pd {

namespace {

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

OutfitModel untrained(const std::string& config_path) {
  DrapeConfig cfg = load_drape_config(config_path);
  torch::manual_seed(0);
  OutfitModel m;
  m.net = std::make_shared<DrapeNet>(cfg);
  (*m.net)->eval();
  m.code_dim = cfg.code_dim;
  m.source = "untrained:" + config_path;
  return m;
}

// Body drape points (1,N,3) and global orientation (1,3) of a posed body.
std::pair<torch::Tensor, torch::Tensor> body_input(const Body& body, const BodyParams& params) {
  const BodyModel& bm = body.model();
  torch::NoGradGuard ng;
  auto betas = torch::tensor(std::vector<float>(params.betas.begin(), params.betas.end())).view({1, -1});
  if (betas.size(1) > bm.num_betas()) betas = betas.slice(1, 0, bm.num_betas());
  auto pose = torch::tensor(std::vector<float>(params.pose.begin(), params.pose.end())).view({1, 72});
  auto trans = torch::tensor(std::vector<float>(params.trans.begin(), params.trans.end())).view({1, 3});
  auto out = lbs(bm, betas, pose, trans);
  auto pts = drape_points(bm, out.vertices);
  return {pts.contiguous(), pose.slice(1, 0, 3).contiguous()};
}

}  // namespace

OutfitModel load_outfit_model(const std::string& path_in, const std::string& body_path) {
  std::string path = path_in;
  if (path.empty()) {
    path = default_drape_model_path();
    if (!std::filesystem::exists(path)) {
      std::string cfg = asset_path("configs/drape_fast.json");
      log_warning("outfit model: no trained weights at ", path, "; using an UNTRAINED network (", cfg, ")");
      return untrained(cfg);
    }
  }
  if (!std::filesystem::exists(path)) throw_error(path, "model file not found");
  if (ends_with(path, ".json")) return untrained(path);
  DrapeModel dm = load_drape_model(path, body_path);
  dm.net->eval();
  OutfitModel m;
  m.net = std::make_shared<DrapeNet>(dm.net);
  m.code_dim = dm.config.code_dim;
  m.source = path;
  if (dm.codes.defined() && dm.codes.dim() == 2 && dm.codes.size(0) > 0) m.codes = dm.codes.detach().clone();
  return m;
}

DrapeFunction make_drape_function(const OutfitModel& model, const Body& body, const BodyParams& params) {
  if (!model.net) throw_error("make_drape_function", "no model loaded");
  check_body_params(params, "drape: body");
  auto [pts, glob] = body_input(body, params);
  auto net = model.net;
  for (auto& p : (*net)->parameters()) p.set_requires_grad(false);
  return [net, pts = pts, glob = glob, source = model.source](const torch::Tensor& codes) {
    const int64_t T = codes.size(0);
    torch::Tensor out = drape_world(*net, pts.expand({T, -1, -1}).contiguous(), glob.expand({T, -1}).contiguous(), codes);
    if (!torch::isfinite(out).all().item<bool>())
      throw_error(source, "the draping network's output is not finite (NaN/inf): corrupt weights, or a non-finite "
                          "outfit code");
    return out;
  };
}

std::vector<float> drape_outfit(const OutfitModel& model, const Body& body, const BodyParams& params,
                                const std::vector<float>& code) {
  if (int(code.size()) != model.code_dim)
    throw_error("drape_outfit", "outfit code has " + std::to_string(code.size()) + " numbers, the model expects " +
                                    std::to_string(model.code_dim));
  torch::NoGradGuard ng;
  auto fn = make_drape_function(model, body, params);
  auto out = fn(torch::tensor(code).view({1, -1}))[0].contiguous();
  return std::vector<float>(out.data_ptr<float>(), out.data_ptr<float>() + out.numel());
}

}  // namespace pd
