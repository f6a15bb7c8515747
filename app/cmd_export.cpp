// Subcommands: export (a fit session's outfit to PLY / OBJ / glb; core/export/export.h), bench export-mesh.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "core/body/pose_sequence.h"
#include "core/export/export.h"
#include "core/export/mesh_bench.h"
#include "core/fit/fit_session.h"
#include "core/util/error.h"
#include "core/util/job.h"

namespace pd::app {

void add_export_commands(Commands& c) {
  struct Opts {
    ExportOptions options;
    std::string pose, format, sequence;
    int frames = 1;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* s = c.root.add_subcommand(
      "export", "Export a fitted outfit (re-draped on a pose) as PLY points, an OBJ mesh or a glTF binary (.glb)");
  s->add_option("--session", o->options.session, "Session folder written by `fit`")->required();
  s->add_option("--appearance", o->options.appearance, "Appearance file (.pt): point colours from its neural render");
  s->add_option("--pose", o->pose, "Pose preset name or pose .json (default: the fitted pose)");
  s->add_option("--frames", o->frames, "glb: an animation of N frames from the rest pose to the pose (ply, obj: the pose)")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  s->add_option("--fps", o->options.fps, "glb animation frames per second")->capture_default_str();
  s->add_option("--sequence", o->sequence,
                "glb: animate a pose sequence (AMASS .npz or the app's JSON: core/body/pose_sequence.h) on the fitted shape")
      ->excludes("--pose")
      ->excludes("--frames");
  s->add_option("--format", o->format, "ply | obj | glb (default: by the --out extension)");
  s->add_option("--model", o->options.model, "Draping model (default: the session's)");
  s->add_option("--out", o->options.out, "Output file")->required();
  s->callback([o] {
    ExportOptions& e = o->options;
    e.format = o->format.empty() ? export_format_of_path(e.out) : parse_export_format(o->format);
    const int frames = e.format == ExportFormat::Glb ? o->frames : 1;
    if (!o->sequence.empty()) {
      if (e.format != ExportFormat::Glb) throw_error("--sequence", "an animation needs --format glb");
      const PoseSequence seq = load_pose_sequence(o->sequence);
      if (seq.frames.size() > 10000)
        throw_error(o->sequence, std::to_string(seq.frames.size()) +
                                     " frames; a glb animation takes at most 10000 (subsample: pose-sequence --stride K)");
      const BodyParams fitted = load_session(e.session).body;
      e.frames = seq.frames;
      for (BodyParams& f : e.frames) f.betas = fitted.betas;  // the fitted person's shape
      e.fps = seq.fps;
    } else {
      e.frames = export_pose_frames(load_session(e.session).body, o->pose, frames);
    }
    nlohmann::json summary;
    run_with_progress_bar("export", [&](JobContext& ctx) { summary = export_session(e, &ctx); });
    std::printf("%s\n", summary.dump().c_str());
  });

  auto b = std::make_shared<ExportMeshBenchOptions>();
  CLI::App* m = c.bench.add_subcommand(
      "export-mesh", "Chamfer of the reconstructed outfit mesh and of its points to the true garments of a data set");
  m->add_option("--data", b->data, "Garment data set folder (the held-out split)")->required();
  m->add_option("--outfits", b->max_outfits, "At most this many outfits (0 = all)")->capture_default_str();
  m->add_option("--poses", b->max_poses, "Poses per outfit (0 = all)")->capture_default_str();
  m->add_option("--trim", b->mesh.trim_spacings, "Density trim distance in mean point spacings")->capture_default_str();
  m->callback([b] {
    nlohmann::json r;
    run_with_progress_bar("bench export-mesh", [&](JobContext& ctx) { r = bench_export_mesh(*b, &ctx); });
    std::printf("%s\n", r.dump().c_str());
  });
}

}  // namespace pd::app
