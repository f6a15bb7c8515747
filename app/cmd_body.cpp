// Subcommands: make-body, body-info, bench lbs.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "app/commands.h"
#include "core/body/body_info.h"
#include "core/body/body_model.h"
#include "core/body/make_body.h"
#include "core/util/files.h"
#include "core/util/job.h"
#include "core/util/log.h"

namespace pd::app {

void add_body_commands(Commands& c) {
  {
    struct Opts {
      std::string out;
      std::string config;
      long long seed = -1;
      double voxel = 0;
      int samples = 0;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* s = c.root.add_subcommand("make-body", "Generate the default body model (SMPL interface) as .npz");
    s->add_option("--out", o->out, "Output .npz (the bundled body is assets/body/default.npz)")->required();
    s->add_option("--config", o->config, "JSON options (default assets/configs/make_body.json)");
    s->add_option("--seed", o->seed, "Seed (shape samples, drape sample list)");
    s->add_option("--voxel", o->voxel, "Marching-cubes cell in metres (smaller = more vertices)");
    s->add_option("--shape-samples", o->samples, "Generated bodies for the shape PCA");
    s->callback([o] {
      std::string cfg = o->config.empty() ? asset_path("configs/make_body.json") : o->config;
      MakeBodyOptions opt = (o->config.empty() && !std::filesystem::exists(cfg)) ? MakeBodyOptions{}
                                                                                  : MakeBodyOptions::from_json_file(cfg);
      if (o->seed >= 0) opt.seed = static_cast<uint64_t>(o->seed);
      if (o->voxel > 0) opt.voxel = o->voxel;
      if (o->samples > 0) opt.shape_samples = o->samples;
      BodyModel model;
      run_with_progress_bar("make-body", [&](JobContext& ctx) { model = make_default_body(opt, &ctx); });
      save_body_model(model, o->out);
      log_info("make-body: wrote ", o->out, " (", model.num_vertices(), " vertices, ", model.faces.size(0), " faces)");
    });
  }
  {
    auto body = std::make_shared<std::string>();
    auto json = std::make_shared<bool>(false);
    CLI::App* s = c.root.add_subcommand("body-info", "Describe a body model file");
    s->add_option("--body", *body, "Body model .npz (default: the bundled default body)");
    s->add_flag("--json", *json, "Print one JSON object");
    s->callback([body, json] {
      nlohmann::json j = body_info(body->empty() ? default_body_path() : *body);
      j["pointdrape_version"] = POINTDRAPE_VERSION_STRING;  // the build that read it (project VERSION)
      if (*json) {
        std::printf("%s\n", j.dump().c_str());
      } else {
        std::printf("%s\n", j.dump(2).c_str());
      }
    });
  }
  {
    auto body = std::make_shared<std::string>();
    auto json = std::make_shared<bool>(false);
    auto iters = std::make_shared<int>(500);
    CLI::App* s = c.bench.add_subcommand("lbs", "Linear blend skinning of the default body: median ms per pose");
    s->add_option("--body", *body, "Body model .npz (default: the bundled default body)");
    s->add_option("--iterations", *iters, "Random poses to time")->capture_default_str();
    s->add_flag("--json", *json, "Print one JSON object");
    s->callback([body, json, iters] {
      nlohmann::json j = bench_lbs(body->empty() ? default_body_path() : *body, *iters);
      if (*json) {
        std::printf("%s\n", j.dump().c_str());
      } else {
        std::printf("lbs (%d vertices): fast path %.3f ms, torch lbs %.3f ms (median of %d poses)\n",
                    j["vertices"].get<int>(), j["fast_ms_median"].get<double>(), j["torch_ms_median"].get<double>(),
                    j["iterations"].get<int>());
      }
    });
  }
}

}  // namespace pd::app
