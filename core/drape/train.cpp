// GLO trainer, 3D code fitting and held-out evaluation (see train.h).
#include "core/drape/train.h"

#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/garment/dataset_io.h"
#include "core/garment/garment_mesh.h"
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

// Rows `rows` of data -> canonical-frame inputs with `P` sampled points (all when P >= N).
struct Batch {
  torch::Tensor body_c;   // (b,P,3) canonical body points
  torch::Tensor target;   // (b,Pt,3) world targets
  CanonicalFrame frame;
};

Batch make_batch(const DrapeData& d, const torch::Tensor& rows, int64_t P, bool sample_targets) {
  Batch b;
  torch::Tensor body = d.body_points.index_select(0, rows);
  b.frame = canonical_frame(body, d.global_orient.index_select(0, rows));
  const int64_t N = body.size(1);
  torch::Tensor tgt = d.targets.index_select(0, rows);
  if (P > 0 && P < N) {
    torch::Tensor idx = torch::randperm(N, torch::kInt64).narrow(0, 0, P);
    body = body.index_select(1, idx);
  }
  const int64_t M = tgt.size(1);
  if (sample_targets && P > 0 && P < M) tgt = tgt.index_select(1, torch::randperm(M, torch::kInt64).narrow(0, 0, P));
  b.body_c = b.frame.to_canonical(body);
  b.target = tgt;
  return b;
}

std::vector<std::vector<int64_t>> rows_by_outfit(const DrapeData& d) {
  std::vector<std::vector<int64_t>> r(d.num_outfits());
  auto acc = d.outfit.accessor<int64_t, 1>();
  for (int64_t i = 0; i < d.num_samples(); ++i) r[acc[i]].push_back(i);
  return r;
}

// The `count` codes of `cand` (K,d) whose drapes fit sample `row` best (Chamfer on up to 1024
// sampled points), best first. Grad mode off.
torch::Tensor best_fitting_codes(DrapeNet& net, const DrapeData& data, int64_t row, const torch::Tensor& cand,
                                 int64_t count, int points) {
  torch::NoGradGuard ng;
  Batch b = make_batch(data, torch::tensor({row}, torch::kInt64), std::min(points, 1024), true);
  std::vector<torch::Tensor> losses;
  for (int64_t k0 = 0; k0 < cand.size(0); k0 += 16) {
    const int64_t k = std::min<int64_t>(16, cand.size(0) - k0);
    torch::Tensor pc = net->forward(b.body_c.expand({k, -1, -1}).contiguous(), cand.narrow(0, k0, k));
    torch::Tensor pw = torch::bmm(pc, b.frame.R.expand({k, -1, -1}).transpose(1, 2)) + b.frame.t;
    losses.push_back(chamfer_squared(pw, b.target.expand({k, -1, -1}).contiguous()));
  }
  torch::Tensor l = torch::cat(losses);
  return cand.index_select(0, std::get<1>(l.topk(std::min<int64_t>(count, l.size(0)), 0, false)));
}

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
  return o;
}

InitFromModel init_from_model(DrapeModel& model, const DrapeModel& src, const std::string& where,
                              const DrapeData* train, JobContext* ctx) {
  // Same parameter shapes are not enough: grid sizes and the output mode change the function.
  const DrapeConfig &c = model.config, &o = src.config;
  const auto heads = [](const DrapeConfig& k) {
    std::ostringstream s;
    for (const auto& block : k.blocks) {
      s << '[';
      for (const auto& h : block) s << h.dim << "D/" << h.grid << '/' << h.features << ' ';
      s << ']';
    }
    return s.str();
  };
  const bool same_trunk = c.code_dim == o.code_dim && c.width == o.width && c.output_hidden == o.output_hidden &&
                          c.output_residual == o.output_residual && c.style_mlp == o.style_mlp;
  const std::string hc = heads(c), ho = heads(o);
  const bool appended = c.blocks.size() > o.blocks.size() && hc.compare(0, ho.size(), ho) == 0;
  if (!same_trunk || (hc != ho && !appended))
    throw_error(where, "network config '" + o.name + "' (width " + std::to_string(o.width) + ", blocks " + ho +
                           ") differs from '" + c.name + "' (width " + std::to_string(c.width) + ", blocks " + hc +
                           "), and is not it with blocks appended");
  InitFromModel r;
  if (appended) {
    model.net->grow_from(*src.net, kGrowGain, where);
    r.grown_blocks = static_cast<int>(c.blocks.size() - o.blocks.size());
  } else {
    torch::NoGradGuard ng;
    // The same config builds the same parameters (names and shapes).
    auto from = src.net->named_parameters();
    for (auto& p : model.net->named_parameters()) p.value().copy_(from[p.key()]);
  }
  torch::NoGradGuard ng;
  const auto class_of = [](const DrapeModel& m, size_t k) {
    return k < m.outfit_classes.size() ? m.outfit_classes[k] : std::string();
  };
  std::map<std::string, int64_t> src_row;
  for (size_t i = 0; i < src.outfit_ids.size(); ++i) src_row[src.outfit_ids[i]] = static_cast<int64_t>(i);
  std::vector<int64_t> fresh;
  for (size_t i = 0; i < model.outfit_ids.size(); ++i) {
    auto it = src_row.find(model.outfit_ids[i]);
    // Ids restart at 00000 in every dataset: an outfit of another set must not take a code.
    if (it == src_row.end() || it->second >= src.codes.size(0) ||
        class_of(src, static_cast<size_t>(it->second)) != class_of(model, i)) {
      fresh.push_back(static_cast<int64_t>(i));
      continue;
    }
    model.codes[static_cast<int64_t>(i)].copy_(src.codes[it->second]);
    ++r.copied;
  }
  if (!train || fresh.empty() || src.codes.size(0) == 0) return r;
  if (train->num_outfits() != model.codes.size(0))
    throw_error(where, "the training data has " + std::to_string(train->num_outfits()) + " outfits for " +
                           std::to_string(model.codes.size(0)) + " codes");
  // Candidates: the source codes of outfits of the same class (all when it has none).
  std::map<std::string, torch::Tensor> by_class;
  const auto candidates_for = [&](const std::string& cls) {
    auto it = by_class.find(cls);
    if (it != by_class.end()) return it->second;
    std::vector<int64_t> rows;
    for (size_t k = 0; k < src.outfit_classes.size() && k < static_cast<size_t>(src.codes.size(0)); ++k)
      if (src.outfit_classes[k] == cls) rows.push_back(static_cast<int64_t>(k));
    torch::Tensor c = rows.empty() ? src.codes : src.codes.index_select(0, torch::tensor(rows, torch::kInt64));
    by_class[cls] = c;
    return c;
  };
  const auto groups = rows_by_outfit(*train);
  for (size_t j = 0; j < fresh.size(); ++j) {
    if (ctx) {
      ctx->check_cancelled();
      ctx->report(static_cast<long>(j), static_cast<long>(fresh.size()), 0.0, "initial codes of the new outfits");
    }
    const auto& rows = groups[static_cast<size_t>(fresh[j])];
    if (rows.empty()) continue;
    torch::manual_seed(static_cast<uint64_t>(fresh[j]));
    const torch::Tensor cand = candidates_for(class_of(model, static_cast<size_t>(fresh[j])));
    const CodeFitOptions fit;  // the start selection of fit_code_3d, no steps
    torch::Tensor z = best_fitting_codes(model.net, *train, rows[0], cand, 1, fit.points);
    model.codes[fresh[j]].copy_(project_to_unit_ball(z).squeeze(0));
    ++r.nearest;
  }
  return r;
}


torch::Tensor fit_code_3d(DrapeModel& model, const DrapeData& data, const std::vector<int64_t>& rows_in,
                          const CodeFitOptions& opt) {
  if (rows_in.empty()) throw_error("fit_code_3d", "no samples to fit");
  torch::manual_seed(opt.seed);
  DrapeNet& net = model.net;
  for (auto& p : net->parameters()) p.set_requires_grad(false);
  torch::Tensor rows = torch::tensor(rows_in, torch::kInt64);
  const int64_t R = rows.size(0);
  const int d = model.config.code_dim;
  // Starting points: the training codes that fit the first sample best.
  torch::Tensor cand = model.codes.defined() && model.codes.size(0) > 0 ? model.codes.detach()
                                                                      : torch::randn({8, d}) * 0.1;
  const torch::Tensor start = best_fitting_codes(net, data, rows_in[0], cand, opt.starts, opt.points);
  const int64_t S = start.size(0);
  torch::Tensor z = start.clone().requires_grad_(true);
  torch::optim::Adam adam({z}, torch::optim::AdamOptions(opt.lr).betas({0.5, 0.9}).eps(1e-4));
  torch::Tensor best = project_to_unit_ball(start.narrow(0, 0, 1)).squeeze(0);
  double best_loss = INFINITY;
  for (int step = 0; step <= opt.steps; ++step) {
    Batch b = make_batch(data, rows, opt.points, true);
    // (S*R) forward: every start on every row.
    torch::Tensor zc = z.repeat_interleave(R, 0);
    torch::Tensor bc = b.body_c.repeat({S, 1, 1});
    torch::Tensor pc = net->forward(bc, zc);
    torch::Tensor pw = torch::bmm(pc, b.frame.R.repeat({S, 1, 1}).transpose(1, 2)) + b.frame.t.repeat({S, 1, 1});
    torch::Tensor per = chamfer_squared(pw, b.target.repeat({S, 1, 1})).view({S, R}).mean(1);  // (S)
    {
      torch::NoGradGuard ng;
      auto [v, i] = per.min(0);
      if (v.item<double>() < best_loss) {
        best_loss = v.item<double>();
        best = project_to_unit_ball(z.detach().index_select(0, i.view({1}))).squeeze(0).clone();
      }
    }
    if (step == opt.steps) break;
    adam.zero_grad();
    per.sum().backward();
    adam.step();
  }
  for (auto& p : net->parameters()) p.set_requires_grad(true);
  return best;
}

DrapeTrainLog train_drape(DrapeModel& model, const DrapeData& train, const DrapeData* val,
                          const DrapeTrainOptions& opt, JobContext* ctx) {
  const auto t0 = Clock::now();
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
      Batch b = make_batch(train, rows, opt.points, true);
      torch::Tensor z = codes.index_select(0, train.outfit.index_select(0, rows));
      torch::Tensor pred = b.frame.to_world(net->forward(b.body_c, z));
      torch::Tensor loss = opt.chamfer_weight * chamfer_squared(pred, b.target).mean();
      if (opt.emd_weight > 0) loss = loss + opt.emd_weight * emd_loss(pred, b.target, opt.emd).mean();
      opt_net.zero_grad();
      opt_codes.zero_grad();
      loss.backward();
      opt_net.step();
      opt_codes.step();
      const double lv = loss.item<double>();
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
        Batch b = make_batch(*val, torch::tensor(rest, torch::kInt64), 0, false);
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

std::string eval_drape(DrapeModel& model, const DrapeData& holdout, const DrapeEvalOptions& opt, JobContext* ctx) {
  if (holdout.num_samples() == 0) throw_error("eval-drape", "the held-out data has no samples");
  DrapeNet& net = model.net;
  net->eval();
  auto groups = rows_by_outfit(holdout);
  std::map<std::string, std::pair<double, int64_t>> per_class, per_class_fit;
  json per_outfit = json::array();
  double chamfer_sum = 0, emd_sum = 0, fit_chamfer_sum = 0;
  int64_t samples = 0, outfits = 0, fit_samples = 0;
  const int64_t G = static_cast<int64_t>(groups.size());
  for (int64_t k = 0; k < G; ++k) {
    if (opt.max_outfits > 0 && outfits >= opt.max_outfits) break;
    if (ctx) {
      ctx->check_cancelled();
      ctx->report(static_cast<long>(k), static_cast<long>(G), samples ? chamfer_sum / samples : 0.0, "outfit " + holdout.outfit_ids[k]);
    }
    const auto& rows = groups[k];
    if (static_cast<int>(rows.size()) <= opt.fit_poses) continue;
    ++outfits;
    std::vector<int64_t> fit_rows(rows.begin(), rows.begin() + opt.fit_poses);
    CodeFitOptions fo = opt.fit;
    fo.seed = opt.fit.seed + static_cast<uint64_t>(k);
    torch::Tensor z = fit_code_3d(model, holdout, fit_rows, fo);
    torch::NoGradGuard ng;
    // The fitting poses at every point: how well the network can drape this outfit at all
    // (against the unseen poses' figure: how well the fitted code carries to new poses).
    double fit_sum = 0;
    for (int64_t r : fit_rows) {
      Batch b = make_batch(holdout, torch::tensor({r}, torch::kInt64), 0, false);
      fit_sum += chamfer_squared(b.frame.to_world(net->forward(b.body_c, z.unsqueeze(0))), b.target).item<double>();
    }
    fit_chamfer_sum += fit_sum;
    fit_samples += static_cast<int64_t>(fit_rows.size());
    auto& fc = per_class_fit[holdout.outfit_classes[k]];
    fc.first += fit_sum;
    fc.second += static_cast<int64_t>(fit_rows.size());
    double outfit_sum = 0;
    for (size_t r = opt.fit_poses; r < rows.size(); ++r) {
      Batch b = make_batch(holdout, torch::tensor({rows[r]}, torch::kInt64), 0, false);
      torch::Tensor pred = b.frame.to_world(net->forward(b.body_c, z.unsqueeze(0)));
      const double c = chamfer_squared(pred, b.target).item<double>();
      chamfer_sum += c;
      outfit_sum += c;
      auto& pc = per_class[holdout.outfit_classes[k]];
      pc.first += c;
      pc.second += 1;
      if (opt.emd) {
        const int64_t P = std::min<int64_t>({pred.size(1), b.target.size(1), static_cast<int64_t>(opt.emd_points)});
        torch::Tensor a = pred.size(1) > P ? pred.index_select(1, torch::randperm(pred.size(1)).narrow(0, 0, P)) : pred;
        torch::Tensor t = b.target.size(1) > P ? b.target.index_select(1, torch::randperm(b.target.size(1)).narrow(0, 0, P))
                                               : b.target;
        emd_sum += emd_loss(a, t, opt.emd_eval).item<double>();
      }
      ++samples;
    }
    const int64_t measured = static_cast<int64_t>(rows.size()) - opt.fit_poses;
    per_outfit.push_back({{"id", holdout.outfit_ids[k]},
                          {"class", holdout.outfit_classes[k]},
                          {"chamfer_m2", outfit_sum / measured},
                          {"fit_chamfer_m2", fit_sum / static_cast<double>(fit_rows.size())},
                          {"poses", measured}});
  }
  if (samples == 0) throw_error("eval-drape", "no outfit has more poses than the fitting poses (" + std::to_string(opt.fit_poses) + ")");
  json out;
  out["chamfer_m2"] = chamfer_sum / samples;
  out["chamfer_convention"] = "mean over samples of (mean squared NN distance pred->gt + gt->pred), m^2";
  json pc = json::object(), pn = json::object();
  double worst = 0;
  for (auto& [cls, v] : per_class) {
    pc[cls] = v.first / v.second;
    pn[cls] = v.second;
    worst = std::max(worst, v.first / v.second);
  }
  out["per_class_chamfer_m2"] = pc;
  json pf = json::object();
  for (auto& [cls, v] : per_class_fit) pf[cls] = v.first / v.second;
  out["fit_chamfer_m2"] = fit_chamfer_sum / fit_samples;
  out["per_class_fit_chamfer_m2"] = pf;
  out["per_class_samples"] = pn;
  out["worst_class_chamfer_m2"] = worst;
  out["per_outfit"] = per_outfit;
  if (opt.emd) {
    out["emd_m"] = emd_sum / samples;
    out["emd_convention"] = "mean over samples of mean matched distance (auction, eps " +
                            std::to_string(opt.emd_eval.eps) + " m^2, " + std::to_string(opt.emd_eval.iterations) +
                            " rounds, " + std::to_string(opt.emd_points) + " points), m";
  }
  out["samples"] = samples;
  out["outfits"] = outfits;
  out["fit_poses"] = opt.fit_poses;
  out["fit_steps"] = opt.fit.steps;
  return out.dump(2);
}

namespace {
// Mean (overall and per class) of `score(outfit, sample, k, p)` over samples p >= skip_poses
// of the first max_outfits outfits of `dataset_dir` (garment vertices read only when
// `with_vertices`); a negative score skips the sample.
template <class Score>
SamplingFloor mean_over_samples(const std::string& dataset_dir, int skip_poses, int max_outfits, bool with_vertices,
                                Score score) {
  const DatasetInfo info = read_dataset_info(dataset_dir);
  SamplingFloor out;
  std::map<std::string, std::pair<double, int64_t>> acc;
  double sum = 0;
  const int K = static_cast<int>(info.outfit_ids.size());
  torch::NoGradGuard ng;
  for (int k = 0; k < K && (max_outfits <= 0 || k < max_outfits); ++k) {
    const OutfitData o = read_outfit(dataset_dir, info.outfit_ids[k], true, with_vertices);
    for (int p = skip_poses; p < static_cast<int>(o.samples.size()); ++p) {
      const double c = score(o, o.samples[p], k, p);
      if (c < 0) continue;
      sum += c;
      auto& e = acc[o.garment_class];
      e.first += c;
      e.second += 1;
      ++out.samples;
    }
  }
  if (out.samples) out.chamfer_m2 = sum / out.samples;
  for (auto& [cls, v] : acc) out.per_class[cls] = v.first / v.second;
  return out;
}

double chamfer_of_clouds(const std::vector<float>& a, const std::vector<float>& b) {
  const int64_t na = static_cast<int64_t>(a.size() / 3), nb = static_cast<int64_t>(b.size() / 3);
  return chamfer_squared(torch::tensor(a).view({1, na, 3}), torch::tensor(b).view({1, nb, 3})).item<double>();
}
}  // namespace

SamplingFloor sampling_floor(const std::string& dataset_dir, int fit_poses, int max_outfits) {
  return mean_over_samples(dataset_dir, fit_poses, max_outfits, true,
                           [](const OutfitData& o, const PoseSampleData& s, int k, int p) -> double {
                             const int64_t n = static_cast<int64_t>(s.points.size() / 3);
                             if (n == 0 || o.rest.faces.empty()) return -1;
                             // Another seed than the generator's: an independent sample of the same surface.
                             const std::vector<float> fresh = sample_surface(
                                 s.vertices, o.rest.faces, static_cast<int>(n), 0x9e3779b9ull * (k + 1) + 7919ull * (p + 1));
                             return chamfer_of_clouds(s.points, fresh);
                           });
}

SamplingFloor dataset_distance(const std::string& dir_a, const std::string& dir_b, int skip_poses, int max_outfits,
                               bool same_sites) {
  const DatasetInfo info_b = read_dataset_info(dir_b);
  const std::set<std::string> ids_b(info_b.outfit_ids.begin(), info_b.outfit_ids.end());
  int64_t other_mesh = 0;
  OutfitData ob;  // b's copy of the outfit being compared, read once per outfit
  SamplingFloor out = mean_over_samples(dir_a, skip_poses, max_outfits, same_sites,
                           [&](const OutfitData& o, const PoseSampleData& s, int k, int p) -> double {
                             if (!ids_b.count(o.id))
                               throw_error(dir_b, "has no outfit " + o.id + " (expected the same outfits as " + dir_a + ")");
                             if (ob.id != o.id) ob = read_outfit(dir_b, o.id, true, same_sites);
                             if (p >= static_cast<int>(ob.samples.size()))
                               throw_error(dir_b + "/" + o.id, "has " + std::to_string(ob.samples.size()) +
                                                                     " pose samples, expected at least " + std::to_string(p + 1));
                             const PoseSampleData& sb = ob.samples[p];
                             float dpose = 0;
                             for (int c = 0; c < 72; ++c) dpose = std::max(dpose, std::abs(sb.pose[c] - s.pose[c]));
                             if (dpose > 1e-5f || ob.garment_class != o.garment_class)
                               throw_error(dir_b + "/" + o.id, "pose sample " + std::to_string(p) +
                                                                     " is not the same outfit and pose as in " + dir_a);
                             if (s.points.empty() || sb.points.empty()) return -1;
                             if (!same_sites) return chamfer_of_clouds(s.points, sb.points);
                             if (ob.rest.faces != o.rest.faces || sb.vertices.size() != s.vertices.size()) {
                               ++other_mesh;  // no corresponding sites
                               return -1;
                             }
                             const SurfaceSites sites = sample_surface_sites(
                                 s.vertices, o.rest.faces, static_cast<int>(s.points.size() / 3),
                                 0x9e3779b9ull * (k + 1) + 7919ull * (p + 1));
                             return chamfer_of_clouds(surface_points(s.vertices, o.rest.faces, sites),
                                                      surface_points(sb.vertices, o.rest.faces, sites));
                           });
  out.skipped_other_mesh = other_mesh;
  return out;
}

}  // namespace pd
