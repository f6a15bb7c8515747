// GLO trainer (see train.h).
#include "core/drape/train.h"

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/drape/code_fit.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/job.h"
#include "core/util/log.h"
#include "core/util/json.h"

namespace pd {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

}  // namespace

DrapeTrainOptions parse_train_options(const std::string& config_json, const std::string& where) {
  DrapeTrainOptions o;
  json j = parse_json(config_json, where);
  if (!j.contains("train")) return o;
  const json& t = j["train"];
  if (!t.is_object()) throw_error(where + ": field 'train'", "expected an object");
  for (auto it = t.begin(); it != t.end(); ++it) {
    const std::string k = it.key();
    const json& v = it.value();
    auto num = [&]() {
      if (!v.is_number()) throw_error(where + ": field 'train." + k + "'", "expected a number");
      return v.get<double>();
    };
    if (k == "epochs") o.epochs = static_cast<int>(num());
    else if (k == "batch") o.batch = static_cast<int>(num());
    else if (k == "points") o.points = static_cast<int>(num());
    else if (k == "lr") o.lr = num();
    else if (k == "lr_codes") o.lr_codes = num();
    else if (k == "lr_decay") o.lr_decay = num();
    else if (k == "chamfer_weight") o.chamfer_weight = num();
    else if (k == "emd_weight") o.emd_weight = num();
    else if (k == "surface_weight") o.surface_weight = num();
    else if (k == "emd_eps") o.emd.eps = static_cast<float>(num());
    else if (k == "emd_iterations") o.emd.iterations = static_cast<int>(num());
    else if (k == "code_init_std") o.code_init_std = num();
    else if (k == "seed") o.seed = static_cast<uint64_t>(num());
    else if (k == "max_minutes") o.max_minutes = num();
    else if (k == "val_outfits") o.val_outfits = static_cast<int>(num());
    else if (k == "val_fit_steps") o.val_fit_steps = static_cast<int>(num());
    else if (k == "comment") continue;
    else throw_error(where + ": field 'train." + k + "'", "unknown training option");
  }
  if (o.epochs < 1 || o.batch < 1 || o.points < 1)
    throw_error(where + ": field 'train'", "epochs, batch and points must be >= 1");
  if (!(o.surface_weight >= 0) || !std::isfinite(o.surface_weight))
    throw_error(where + ": field 'train.surface_weight'", "expected a finite number >= 0");
  return o;
}

DrapeTrainLog train_drape(DrapeModel& model, const DrapeData& train_data, const DrapeData* val,
                          const DrapeTrainOptions& opt, JobContext* ctx) {
  const auto t0 = Clock::now();
  DrapeData train = train_data;  // a shallow copy: the tensors are shared
  if (opt.surface_weight > 0 && !train.target_normals.defined() && train.num_samples() > 0) {
    compute_target_normals(train);
    log_info("train-drape: target normals of ", train.num_samples(), " samples (16 neighbours) in ",
             seconds_since(t0), " s");
  }
  const int64_t S = train.num_samples(), K = train.num_outfits();
  if (S == 0 || K == 0) throw_error("train-drape", "the training data has no samples");
  if (model.codes.size(0) != K)
    throw_error("train-drape", "model has " + std::to_string(model.codes.size(0)) + " codes for " +
                                   std::to_string(K) + " training outfits");
  DrapeNet& net = model.net;
  net->train();
  torch::Tensor codes = model.codes.detach().clone().requires_grad_(true);
  torch::optim::Adam opt_net(net->parameters(), torch::optim::AdamOptions(opt.lr));
  torch::optim::Adam opt_codes({codes}, torch::optim::AdamOptions(opt.lr_codes));
  DrapeTrainLog log;
  int start_epoch = 0;
  json history = json::object();
  if (opt.resume && !opt.checkpoint.empty() && std::filesystem::exists(opt.checkpoint)) {
    DrapeModel ck = load_drape_model(opt.checkpoint);
    json tj = json::parse(ck.training_json);
    if (ck.codes.size(0) != K) throw_error(opt.checkpoint, "checkpoint was trained on other data (code count)");
    torch::NoGradGuard ng;
    auto src = ck.net->named_parameters();
    for (auto& p : net->named_parameters()) p.value().copy_(src[p.key()]);
    codes.copy_(ck.codes);
    start_epoch = tj.value("epochs_done", 0);
    log.train_loss = tj.value("train_loss", std::vector<double>{});
    log.val_chamfer = tj.value("val_chamfer_m2", std::vector<double>{});
    log.steps = tj.value("steps", 0);
    if (std::filesystem::exists(opt.checkpoint + ".optim")) {
      torch::serialize::InputArchive ar;
      ar.load_from(opt.checkpoint + ".optim");
      torch::serialize::InputArchive a1, a2;
      ar.read("net", a1);
      ar.read("codes", a2);
      opt_net.load(a1);
      opt_codes.load(a2);
    }
    log_info("train-drape: resumed from ", opt.checkpoint, " after epoch ", start_epoch);
  }
  const int64_t steps_per_epoch = (S + opt.batch - 1) / opt.batch;
  const int64_t total = steps_per_epoch * opt.epochs;
  bool out_of_time = false;
  auto finish_model = [&](int epochs_done) {
    model.codes = project_to_unit_ball(codes.detach()).clone();
    json tj;
    tj["command"] = opt.command;
    tj["seed"] = opt.seed;
    tj["epochs_done"] = epochs_done;
    tj["epochs"] = opt.epochs;
    tj["steps"] = log.steps;
    tj["train_samples"] = S;
    tj["train_outfits"] = K;
    tj["points_per_sample"] = opt.points;
    tj["batch"] = opt.batch;
    tj["seconds"] = log.seconds;
    tj["train_loss"] = log.train_loss;
    std::vector<double> vc;
    for (double v : log.val_chamfer) vc.push_back(std::isnan(v) ? -1.0 : v);
    tj["val_chamfer_m2"] = vc;
    model.training_json = tj.dump();
  };
  // The model (after finish_model) and both optimisers' state, each written atomically.
  auto save_checkpoint = [&] {
    save_drape_model(model, opt.checkpoint);
    torch::serialize::OutputArchive ar, a1, a2;
    opt_net.save(a1);
    opt_codes.save(a2);
    ar.write("net", a1);
    ar.write("codes", a2);
    std::ostringstream os;
    ar.save_to(os);
    write_file_atomic(opt.checkpoint + ".optim", os.str());
  };
  for (int epoch = start_epoch; epoch < opt.epochs && !out_of_time; ++epoch) {
    torch::manual_seed(opt.seed * 1000003ull + static_cast<uint64_t>(epoch));
    const double decay = std::pow(opt.lr_decay, epoch);
    for (auto& g : opt_net.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(opt.lr * decay);
    for (auto& g : opt_codes.param_groups())
      static_cast<torch::optim::AdamOptions&>(g.options()).lr(opt.lr_codes * decay);
    torch::Tensor order = torch::randperm(S, torch::kInt64);
    double sum = 0;
    int64_t n = 0;
    for (int64_t s0 = 0; s0 < S; s0 += opt.batch) {
      if (ctx) ctx->check_cancelled();
      torch::Tensor rows = order.narrow(0, s0, std::min<int64_t>(opt.batch, S - s0));
      DrapeBatch b = make_drape_batch(train, rows, opt.points, true);
      torch::Tensor z = codes.index_select(0, train.outfit.index_select(0, rows));
      torch::Tensor pred = b.frame.to_world(net->forward(b.body_c, z));
      torch::Tensor loss = opt.chamfer_weight * chamfer_squared(pred, b.target).mean();
      if (opt.emd_weight > 0) loss = loss + opt.emd_weight * emd_loss(pred, b.target, opt.emd).mean();
      if (opt.surface_weight > 0) loss = loss + opt.surface_weight * surface_squared(pred, b.target, b.target_normal).mean();
      const double lv = loss.item<double>();
      opt_net.zero_grad();
      opt_codes.zero_grad();
      loss.backward();
      // A non-finite loss or gradient stops training before the step: the weights and codes stay
      // those of the last good step, and the last checkpoint is left as it was (a NaN model is
      // never written). A NaN target can give a finite loss (the nearest-neighbour minimum skips
      // it) but a NaN gradient, hence both checks.
      std::vector<torch::Tensor> finite{torch::isfinite(loss.detach())};
      for (const auto& p : net->parameters())
        if (p.grad().defined()) finite.push_back(torch::isfinite(p.grad()).all());
      if (codes.grad().defined()) finite.push_back(torch::isfinite(codes.grad()).all());
      if (!torch::stack(finite).all().item<bool>())
        throw_error("train-drape", "the loss or its gradient is not finite (loss " + std::to_string(lv) + ") at epoch " +
                                       std::to_string(epoch + 1) + ", step " + std::to_string(s0 / opt.batch + 1) +
                                       " of " + std::to_string(steps_per_epoch) + " (training step " +
                                       std::to_string(log.steps + 1) +
                                       "): NaN/inf in the training data (check-data) or a diverging learning rate; " +
                                       (!opt.checkpoint.empty() && std::filesystem::exists(opt.checkpoint)
                                            ? "the checkpoint " + opt.checkpoint + " keeps the last complete epoch"
                                            : std::string("no model is written")));
      opt_net.step();
      opt_codes.step();
      sum += lv;
      ++n;
      ++log.steps;
      if (ctx)
        ctx->report(static_cast<long>(epoch * steps_per_epoch + s0 / opt.batch + 1), static_cast<long>(total), lv,
                    "epoch " + std::to_string(epoch + 1) + "/" + std::to_string(opt.epochs));
      if (opt.max_minutes > 0 && seconds_since(t0) > opt.max_minutes * 60) {
        out_of_time = true;
        break;
      }
    }
    if (n < steps_per_epoch) {
      // Stopped inside the epoch: keep the weights of the steps taken, but count only the
      // complete epochs, so that --resume runs this epoch again in full (same order: the
      // permutation is seeded per epoch).
      log.seconds = seconds_since(t0);
      log_info("train-drape: time limit reached in epoch ", epoch + 1, " after ", n, " of ", steps_per_epoch,
               " steps; ", epoch, " epochs complete (--resume repeats epoch ", epoch + 1, ")");
      if (!opt.checkpoint.empty()) {
        finish_model(epoch);
        save_checkpoint();
      }
      break;
    }
    log.train_loss.push_back(sum / n);
    // Validation: held-out outfits, codes fitted on their first pose, Chamfer on the others.
    double vchamfer = NAN;
    if (val && val->num_samples() > 0 && opt.val_outfits > 0) {
      net->eval();
      auto groups = rows_by_outfit(*val);
      double acc = 0;
      int64_t cnt = 0;
      CodeFitOptions fo;
      fo.steps = opt.val_fit_steps;
      fo.starts = 2;
      fo.points = 1024;
      fo.seed = opt.seed;
      model.codes = project_to_unit_ball(codes.detach());
      for (int k = 0, used = 0; k < static_cast<int>(groups.size()) && used < opt.val_outfits; ++k) {
        if (groups[k].size() < 2) continue;
        ++used;
        torch::Tensor z = fit_code_3d(model, *val, {groups[k][0]}, fo);
        torch::NoGradGuard ng;
        std::vector<int64_t> rest(groups[k].begin() + 1, groups[k].end());
        DrapeBatch b = make_drape_batch(*val, torch::tensor(rest, torch::kInt64), 0, false);
        torch::Tensor pred = b.frame.to_world(net->forward(b.body_c, z.unsqueeze(0).expand({b.body_c.size(0), -1})));
        acc += chamfer_squared(pred, b.target).sum().item<double>();
        cnt += b.body_c.size(0);
      }
      if (cnt) vchamfer = acc / cnt;
      net->train();
    }
    log.val_chamfer.push_back(vchamfer);
    log.seconds = seconds_since(t0);
    log_info("train-drape: epoch ", epoch + 1, "/", opt.epochs, " loss ", log.train_loss.back(), " val chamfer_m2 ",
             vchamfer, " (", static_cast<int>(log.seconds), " s)");
    finish_model(epoch + 1);
    if (!opt.checkpoint.empty()) save_checkpoint();
    if (out_of_time) log_info("train-drape: time limit reached after epoch ", epoch + 1);
  }
  log.seconds = seconds_since(t0);
  net->eval();
  finish_model(static_cast<int>(log.train_loss.size()));
  return log;
}

}  // namespace pd
