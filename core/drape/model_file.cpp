// Draping-model files (see model_file.h).
#include "core/drape/model_file.h"

#include <torch/torch.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "core/body/body_model.h"
#include "core/io/torch_archive.h"
#include "core/util/error.h"
#include "core/util/hash.h"
#include "core/util/files.h"

namespace pd {

void check_body_fingerprint(const std::string& path, const std::string& what, const std::string& fingerprint,
                            const std::string& body_name, const std::string& body_path, const std::string& remedy) {
  const std::string fp = body_fingerprint(body_path);
  if (fp != fingerprint) {
    // A file that is not a body model at all (garbage, a model file passed as --body) is
    // named as such rather than as "another body": load_body_model says what is wrong.
    load_body_model(body_path);
    throw_error(path, "this " + what + " for another body model ('" + body_name + "', fingerprint " + fingerprint +
                          ") than " + body_path + " (fingerprint " + fp + "); " + remedy);
  }
}

std::string body_fingerprint(const std::string& body_path) {
  const std::string bytes = read_file(body_path);
  return fnv1a64_hex(bytes.data(), bytes.size());
}

DrapeModel make_drape_model(const DrapeConfig& config, int num_codes, double init_std, uint64_t seed) {
  torch::manual_seed(seed);
  DrapeModel m;
  m.config = config;
  m.net = DrapeNet(config);
  m.codes = torch::randn({num_codes, config.code_dim}) * init_std;
  return m;
}

void save_drape_model(const DrapeModel& model, const std::string& path) {
  nlohmann::json meta;
  meta["format"] = "pointdrape-drape-model";
  meta["version"] = 1;
  meta["body_fingerprint"] = model.body_fingerprint;
  meta["body_name"] = model.body_name;
  meta["outfit_ids"] = model.outfit_ids;
  meta["outfit_classes"] = model.outfit_classes;
  meta["training"] = nlohmann::json::parse(model.training_json.empty() ? "{}" : model.training_json);
  torch::serialize::OutputArchive ar;
  ar.write("config", string_tensor(model.config.json));
  ar.write("meta", string_tensor(meta.dump()));
  ar.write("codes", model.codes.detach().contiguous());
  torch::serialize::OutputArchive net_ar;
  model.net->save(net_ar);
  ar.write("net", net_ar);
  save_archive_atomic(ar, path);
}

DrapeModel load_drape_model(const std::string& path, const std::string& body_path) {
  DrapeModel m;
  torch::serialize::InputArchive ar;
  load_archive(ar, path, "draping model");
  nlohmann::json meta;
  try {
    torch::Tensor cfg, mt;
    ar.read("config", cfg);
    ar.read("meta", mt);
    ar.read("codes", m.codes);
    m.config = parse_drape_config(tensor_string(cfg), path + ": config");
    meta = nlohmann::json::parse(tensor_string(mt));
    m.net = DrapeNet(m.config);
    torch::serialize::InputArchive net_ar;
    ar.read("net", net_ar);
    m.net->load(net_ar);
  } catch (const pd::Error&) {
    throw;
  } catch (const std::exception& e) {
    throw_error(path, "malformed draping model (a record is missing or corrupt: " + torch_error_text(e) + ")");
  }
  // Weights that are NaN or infinite (corrupt, or saved from a diverged run) are refused
  // here rather than drawing NaN points later.
  check_finite_tensor(m.codes, path + ": codes");
  for (const auto& p : m.net->named_parameters()) check_finite_tensor(p.value(), path + ": parameter '" + p.key() + "'");
  for (const auto& b : m.net->named_buffers()) check_finite_tensor(b.value(), path + ": buffer '" + b.key() + "'");
  if (meta.value("format", "") != "pointdrape-drape-model")
    throw_error(path, "not a PointDrape draping model (meta.format)");
  m.body_fingerprint = meta.value("body_fingerprint", "");
  m.body_name = meta.value("body_name", "");
  m.outfit_ids = meta.value("outfit_ids", std::vector<std::string>{});
  m.outfit_classes = meta.value("outfit_classes", std::vector<std::string>{});
  m.training_json = meta.contains("training") ? meta["training"].dump() : "{}";
  if (m.codes.dim() != 2 || m.codes.size(1) != m.config.code_dim)
    throw_error(path + ": codes", "expected (K," + std::to_string(m.config.code_dim) + ")");
  if (!body_path.empty())
    check_body_fingerprint(path, "draping model was trained", m.body_fingerprint, m.body_name, body_path,
                           "retrain it with `pointdrape train-drape --body " + body_path + "`");
  m.net->eval();
  return m;
}

std::string default_drape_model_path() { return asset_path("models/drape_default.pt"); }

}  // namespace pd
