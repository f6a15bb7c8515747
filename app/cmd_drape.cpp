// Subcommands: train-drape, eval-drape, make-sliders, eval-sliders, compare-garments, bench drape.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/commands.h"
#include "core/body/body_model.h"
#include "core/drape/drape_data.h"
#include "core/drape/model_file.h"
#include "core/drape/train.h"
#include "core/drape/warm_start.h"
#include "core/eval/dataset_distance.h"
#include "core/eval/drape_bench.h"
#include "core/eval/eval_drape.h"
#include "core/eval/eval_sliders.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/job.h"
#include "core/util/log.h"

namespace pd::app {

namespace {
std::string command_line(const std::vector<std::string>& parts) {
  std::ostringstream s;
  s << "pointdrape";
  for (const auto& p : parts) s << ' ' << p;
  return s.str();
}
// A count option that must be at least 1.
void require_positive(const char* option, int value) {
  if (value < 1) throw_error(option, "expected a positive count, got " + std::to_string(value));
}
}  // namespace

void add_drape_commands(Commands& c) {
  {
    struct Opts {
      std::string data, val, config, out, body, init;
      long long seed = -1;
      int epochs = 0, max_outfits = 0;
      double max_minutes = 0;
      bool resume = false;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* s = c.root.add_subcommand("train-drape", "Train the draping network (GLO: network + one code per outfit)");
    s->add_option("--data", o->data, "Training dataset folder (make-garments output)")->required();
    s->add_option("--val", o->val, "Validation dataset folder (codes fitted on the first pose each epoch)");
    s->add_option("--config", o->config, "Network + training config JSON (default: the bundled configs/drape_fast.json)");
    s->add_option("--out", o->out, "Output model file (.pt)")->required();
    s->add_option("--body", o->body, "Body model the data were made with (default: the bundled body)");
    s->add_option("--seed", o->seed, "Seed (overrides train.seed)");
    s->add_option("--epochs", o->epochs, "Epochs (overrides train.epochs)");
    s->add_option("--max-minutes", o->max_minutes, "Stop after this wall time (saves what it has)");
    s->add_option("--max-outfits", o->max_outfits, "Use only the first N training outfits");
    s->add_flag("--resume", o->resume, "Resume from the checkpoint <out>.ckpt when it exists");
    s->add_option("--init", o->init,
                  "Start from this model's network and the codes of outfits with the same id and class (e.g. after "
                  "extending the dataset); a --config that is this model's with blocks appended grows it; ignored "
                  "when --resume finds a checkpoint");
    s->callback([o, s] {
      std::vector<std::string> args;
      for (const auto* opt : s->get_options())
        if (opt->count() > 0 && opt->get_name() != "--help") {
          args.push_back(opt->get_name());
          if (opt->get_type_size() != 0)
            for (const auto& r : opt->results()) args.push_back(r);
        }
      const std::string cfg_path = o->config.empty() ? asset_path("configs/drape_fast.json") : o->config;
      DrapeConfig cfg = load_drape_config(cfg_path);
      DrapeTrainOptions topt = parse_train_options(cfg.json, cfg_path);
      if (o->seed >= 0) topt.seed = static_cast<uint64_t>(o->seed);
      if (o->epochs > 0) topt.epochs = o->epochs;
      if (o->max_minutes > 0) topt.max_minutes = o->max_minutes;
      topt.checkpoint = o->out + ".ckpt";
      topt.resume = o->resume;
      topt.command = "train-drape " + [&] {
        std::string r;
        for (auto& a : args) r += (r.empty() ? "" : " ") + a;
        return r;
      }();
      const std::string body_path = o->body.empty() ? default_body_path() : o->body;
      BodyModel body = load_body_model(body_path);
      DrapeData train = load_drape_data(o->data, body, o->max_outfits);
      DrapeData val;
      if (!o->val.empty()) val = load_drape_data(o->val, body, topt.val_outfits);
      DrapeModel model = make_drape_model(cfg, static_cast<int>(train.num_outfits()), topt.code_init_std, topt.seed);
      model.outfit_ids = train.outfit_ids;
      model.outfit_classes = train.outfit_classes;
      model.body_fingerprint = body_fingerprint(body_path);
      model.body_name = std::filesystem::path(body_path).filename().string();
      if (!o->init.empty() && o->resume && std::filesystem::exists(topt.checkpoint)) {
        log_info("train-drape: resuming ", topt.checkpoint, "; --init ", o->init, " is not used");
      } else if (!o->init.empty()) {
        const DrapeModel src = load_drape_model(o->init, body_path);
        InitFromModel r;
        run_with_progress_bar("train-drape --init", [&](JobContext& ctx) {
          r = init_from_model(model, src, "--init " + o->init, &train, &ctx);
        });
        log_info("train-drape: network from ", o->init,
                 r.grown_blocks ? " grown by " + std::to_string(r.grown_blocks) + (r.grown_blocks == 1 ? " block" : " blocks")
                                : std::string(),
                 "; of ", model.outfit_ids.size(), " outfit codes ", r.copied, " copied by id, ", r.nearest,
                 " started from its best-fitting code");
      }
      DrapeTrainLog log;
      run_with_progress_bar("train-drape", [&](JobContext& ctx) {
        log = train_drape(model, train, val.num_samples() ? &val : nullptr, topt, &ctx);
      });
      save_drape_model(model, o->out);
      log_info("train-drape: wrote ", o->out, " (", model.net->num_parameters(), " parameters, ", log.steps,
               " steps, ", static_cast<int>(log.seconds), " s)");
      std::printf("%s\n", model.training_json.c_str());
    });
  }
  {
    struct Opts {
      std::string model, data, body;
      bool json = false, no_emd = false, no_floor = false;
      int fit_poses = 2, fit_steps = 100, max_outfits = 0;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* s = c.root.add_subcommand("eval-drape", "Held-out evaluation: fit codes on the first poses, measure the others");
    s->add_option("--model", o->model, "Model file (default: the shipped model)");
    s->add_option("--data", o->data, "Held-out dataset folder")->required();
    s->add_option("--body", o->body, "Body model (default: the bundled body)");
    s->add_option("--fit-poses", o->fit_poses, "Poses per outfit used to fit its code")->capture_default_str();
    s->add_option("--fit-steps", o->fit_steps, "Adam steps of the 3D code fit")->capture_default_str();
    s->add_option("--max-outfits", o->max_outfits, "Evaluate at most N outfits (0 = all)");
    s->add_flag("--no-emd", o->no_emd, "Skip the EMD metric");
    s->add_flag("--no-floor", o->no_floor, "Skip the sampling floor (the score of the true surface resampled)");
    s->add_flag("--json", o->json, "Print one JSON object");
    s->callback([o] {
      const std::string body_path = o->body.empty() ? default_body_path() : o->body;
      const std::string model_path = o->model.empty() ? default_drape_model_path() : o->model;
      DrapeModel model = load_drape_model(model_path, body_path);
      BodyModel body = load_body_model(body_path);
      DrapeData data = load_drape_data(o->data, body, o->max_outfits);
      DrapeEvalOptions eo;
      eo.fit_poses = o->fit_poses;
      eo.fit.steps = o->fit_steps;
      eo.emd = !o->no_emd;
      eo.max_outfits = o->max_outfits;
      std::string result;
      run_with_progress_bar("eval-drape", [&](JobContext& ctx) { result = eval_drape(model, data, eo, &ctx); });
      check_eval_drape_finite(result, model_path);
      nlohmann::json j = nlohmann::json::parse(result);
      if (!o->no_floor) {
        const SamplingFloor fl = sampling_floor(o->data, o->fit_poses, o->max_outfits);
        j["sampling_floor_chamfer_m2"] = fl.chamfer_m2;
        j["per_class_sampling_floor_m2"] = fl.per_class;
        j["sampling_floor_convention"] =
            "the stored target points against an independent area-uniform resampling of the same simulated surface "
            "(as many points), same Chamfer convention: what a prediction exactly on the true surface scores";
      }
      std::printf("%s\n", (o->json ? j.dump() : j.dump(2)).c_str());
    });
  }
  {
    auto o = std::make_shared<MakeSlidersOptions>();
    CLI::App* s = c.root.add_subcommand(
        "make-sliders", "Fit the semantic outfit sliders (longer, wider, looser, longer sleeves) to a model's training codes");
    s->add_option("--model", o->model, "Model file (default: the shipped model)");
    s->add_option("--garments-config", o->garment_config,
                  "Garment generator config the training set was made with (default: the bundled garments.json)");
    s->add_option("--body", o->body, "Body model (default: the bundled body)");
    s->add_option("--seed", o->seed, "make-garments --seed of the training set")->capture_default_str();
    s->add_option("--split", o->split, "make-garments --split of the training set")->capture_default_str();
    s->add_option("--data", o->data,
                  "The training set's folder: read its outfits' parameters instead of regenerating them (a set grown "
                  "with --resume --class, or mixed configs)");
    s->add_option("--min-samples", o->min_samples, "Fewest outfits of a class that get a slider")->capture_default_str();
    s->add_option("--min-r2", o->min_r2_heldout, "Lowest held-out R^2 of a parameter on the codes that gets a slider")
        ->capture_default_str();
    s->add_option("--out", o->out, "Sliders JSON to write")->required();
    s->callback([o] {
      nlohmann::json j;
      run_with_progress_bar("make-sliders", [&](JobContext& ctx) { j = make_outfit_sliders(*o, &ctx); });
      std::printf("%s\n", j.dump(2).c_str());
    });
  }
  {
    struct Opts : EvalSlidersOptions {
      bool json = false;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* s = c.root.add_subcommand(
        "eval-sliders", "Measure the semantic sliders on draped clouds: own feature change against the others'");
    s->add_option("--model", o->model, "Model file (default: the shipped model)");
    s->add_option("--sliders", o->sliders, "Sliders JSON (default: the shipped assets/models/outfit_sliders.json)");
    s->add_option("--body", o->body, "Body model (default: the bundled body)");
    s->add_option("--codes", o->codes_per_class, "Training codes per class")->capture_default_str();
    s->add_option("--amount", o->amount, "Each code is draped at -amount, 0, +amount")->capture_default_str();
    s->add_option("--class", o->only_class, "Only this outfit class");
    s->add_option("--half", o->half, "Codes measured: 1 = odd half of each class (make-sliders validated on the even), 0 = even")
        ->capture_default_str();
    s->add_flag("--json", o->json, "Print one JSON object");
    s->callback([o] {
      nlohmann::json j;
      run_with_progress_bar("eval-sliders", [&](JobContext& ctx) { j = eval_outfit_sliders(*o, &ctx); });
      std::printf("%s\n", (o->json ? j.dump() : j.dump(2)).c_str());
    });
  }
  {
    struct Opts {
      std::string a, b;
      int skip_poses = 0, max_outfits = 0;
      bool json = false, same_sites = false;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* s = c.root.add_subcommand(
        "compare-garments", "Chamfer between matching samples of two garment datasets (same seed, other schedule)");
    s->add_option("a", o->a, "Dataset folder")->required();
    s->add_option("b", o->b, "Dataset folder with the same outfits and poses")->required();
    s->add_option("--skip-poses", o->skip_poses, "Skip the first N pose samples of each outfit")->capture_default_str();
    s->add_option("--max-outfits", o->max_outfits, "Compare at most N outfits (0 = all)");
    s->add_flag("--same-sites", o->same_sites,
                "Compare the two drapes at the same surface points, not the stored points (samples of another garment mesh are left out and counted)");
    s->add_flag("--json", o->json, "Print one JSON object");
    s->callback([o] {
      const SamplingFloor d = dataset_distance(o->a, o->b, o->skip_poses, o->max_outfits, o->same_sites);
      nlohmann::json j;
      j["chamfer_m2"] = d.chamfer_m2;
      j["per_class_chamfer_m2"] = d.per_class;
      j["samples"] = d.samples;
      if (o->same_sites) j["skipped_other_mesh"] = d.skipped_other_mesh;
      j["convention"] = std::string("mean over matching samples of the squared Chamfer (both directions summed) of ") +
                        (o->same_sites ? "the same surface sites on both drapes" : "the stored points") + ", m^2";
      std::printf("%s\n", (o->json ? j.dump() : j.dump(2)).c_str());
    });
  }
  {
    auto o = std::make_shared<DrapeBenchOptions>();
    auto json = std::make_shared<bool>(false);
    CLI::App* s = c.bench.add_subcommand("drape", "Draping-network forward time at 8192 points: shipped vs paper size");
    s->add_option("--model", o->model, "Model file (default: the shipped model)");
    s->add_option("--paper-config", o->paper_config, "Paper-size config (default assets/configs/drape_paper.json)");
    s->add_option("--repeats", o->repeats, "Timed forwards of the shipped model")->capture_default_str();
    s->add_option("--paper-repeats", o->paper_repeats, "Timed forwards of the paper-size model")->capture_default_str();
    s->add_option("--points", o->points, "Points per forward")->capture_default_str();
    s->add_flag("--backward", o->backward, "Also time forward+backward");
    s->add_option("--code-grad", o->code_grad_batch,
                  "Also time the outfit fit's step (frozen weights, gradient w.r.t. this many codes)");
    s->add_option("--code-grad-repeats", o->code_grad_repeats, "Timed code-gradient steps")->capture_default_str();
    s->add_option("--profile", o->profile, "With --code-grad: write a chrome://tracing profile of one step here");
    s->add_flag("--json", *json, "Print one JSON object");
    s->callback([o, json] {
      // Counts checked before any model is loaded: 0 points would drape nothing, 0 repeats time nothing.
      require_positive("--points", o->points);
      require_positive("--repeats", o->repeats);
      require_positive("--paper-repeats", o->paper_repeats);
      require_positive("--code-grad-repeats", o->code_grad_repeats);
      if (o->code_grad_batch < 0) throw_error("--code-grad", "expected a batch of codes >= 0, got " + std::to_string(o->code_grad_batch));
      nlohmann::json j = bench_drape(*o);
      std::printf("%s\n", *json ? j.dump().c_str() : j.dump(2).c_str());
    });
  }
}

}  // namespace pd::app
