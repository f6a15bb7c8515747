// Subcommands: make-garments, check-data, import-cloth3d, preview-garment, bench garments.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>

#include "app/commands.h"
#include "core/garment/check_data.h"
#include "core/garment/cloth3d.h"
#include "core/garment/generate.h"
#include "core/garment/preview.h"
#include "core/util/error.h"
#include "core/util/job.h"

namespace pd::app {

void add_garment_commands(Commands& c) {
  {
    auto o = std::make_shared<MakeGarmentsOptions>();
    CLI::App* s = c.root.add_subcommand("make-garments", "Generate the synthetic garment dataset (XPBD-draped outfits)");
    s->add_option("--out", o->out, "Output dataset folder")->required();
    s->add_option("--outfits", o->outfits, "Number of outfits")->capture_default_str();
    s->add_option("--poses", o->poses, "Pose samples per outfit")->capture_default_str();
    s->add_option("--seed", o->seed, "Seed (combined with the split)")->capture_default_str();
    s->add_option("--split", o->split, "train | val | holdout")->capture_default_str();
    s->add_option("--config", o->config_path, "Generator config (default assets/configs/garments.json)");
    s->add_option("--body", o->body_path, "Body model .npz (default: the shipped default body)");
    s->add_option("--threads", o->threads, "Outfits simulated in parallel (0 = all cores)")->capture_default_str();
    s->add_flag("--resume", o->resume, "Keep outfit folders already complete in --out");
    s->add_option("--class", o->only_class, "Only this outfit class (e.g. skirt, top+trousers)");
    s->callback([o] {
      run_with_progress_bar("make-garments", [o](JobContext& ctx) { make_garments(*o, &ctx); });
    });
  }
  {
    struct Opts {
      std::string dir, body, out = "preview.png";
      int outfit = 0, pose = 0, size = 400;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* s = c.root.add_subcommand("preview-garment", "Render one dataset sample (front | side) to a PNG (or .ppm) image");
    s->add_option("dir", o->dir, "Dataset folder")->required();
    s->add_option("--outfit", o->outfit, "Outfit index")->capture_default_str();
    s->add_option("--pose", o->pose, "Pose sample index")->capture_default_str();
    s->add_option("--body", o->body, "Body model .npz (default body when empty)");
    s->add_option("--out", o->out, "Output image (.png or .ppm)")->capture_default_str();
    s->add_option("--size", o->size, "View size in pixels")->capture_default_str();
    s->callback([o] { preview_dataset_sample(o->dir, o->outfit, o->pose, o->body, o->out, o->size); });
  }
  {
    struct Opts {
      std::string dir;
      CheckDataOptions check;
      bool json = false;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* s = c.root.add_subcommand("check-data", "Dataset statistics and quality checks (penetration, stretch, NaN, hems)");
    s->add_option("dir", o->dir, "Dataset folder")->required();
    s->add_flag("--json", o->json, "Print one JSON object (default: indented JSON)");
    s->add_option("--body", o->check.body_path, "Body model .npz overriding the dataset's");
    s->add_option("--max-outfits", o->check.max_outfits, "Check only the first N outfits (0 = all)");
    s->callback([o] {
      nlohmann::json j = check_garment_dataset(o->dir, o->check);
      std::printf("%s\n", o->json ? j.dump().c_str() : j.dump(2).c_str());
      if (!j.value("pass", false)) {
        std::string why;
        for (const auto& f : j["failures"]) why += (why.empty() ? "" : "; ") + f.get<std::string>();
        throw_error(o->dir, "check-data failed: " + why);  // exit status 1
      }
    });
  }
  {
    auto o = std::make_shared<ImportCloth3dOptions>();
    CLI::App* s = c.root.add_subcommand("import-cloth3d", "Convert CLOTH3D sequences (info.mat, .obj, .pc16/.pc2) to the dataset format");
    s->add_option("src", o->src, "A CLOTH3D sequence folder or a folder of them")->required();
    s->add_option("--out", o->out, "Output dataset folder")->required();
    s->add_option("--every", o->every, "Keep every n-th frame")->capture_default_str();
    s->add_option("--max-sequences", o->max_sequences, "Import at most N sequences (0 = all)")->capture_default_str();
    s->add_option("--seed", o->seed, "Seed of the surface point sampling")->capture_default_str();
    s->callback([o] {
      run_with_progress_bar("import-cloth3d", [o](JobContext& ctx) { import_cloth3d(*o, &ctx); });
    });
  }
  {
    struct Opts {
      std::string cls = "dress", config, body;
      int vertices = 5000, samples = 4;
      bool json = false;
    };
    auto o = std::make_shared<Opts>();
    CLI::App* s = c.bench.add_subcommand("garments", "Settled pose samples per second per core (XPBD, one outfit)");
    s->add_option("--class", o->cls, "Outfit class")->capture_default_str();
    s->add_option("--vertices", o->vertices, "Target garment vertices")->capture_default_str();
    s->add_option("--samples", o->samples, "Timed pose samples")->capture_default_str();
    s->add_option("--config", o->config, "Generator config");
    s->add_option("--body", o->body, "Body model .npz");
    s->add_flag("--json", o->json, "Print one JSON object");
    s->callback([o] {
      nlohmann::json j = bench_garments(o->cls, o->vertices, o->samples, o->config, o->body);
      j["command"] = "pointdrape bench garments --class " + o->cls + " --vertices " + std::to_string(o->vertices) +
                     " --samples " + std::to_string(o->samples) + " --json";
      std::printf("%s\n", o->json ? j.dump().c_str() : j.dump(2).c_str());
    });
  }
}

}  // namespace pd::app
