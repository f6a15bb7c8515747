// The Export step's logic (see export.h).
#include "ui/export.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "core/export/export.h"
#include "core/fit/fit_session.h"
#include "core/util/error.h"
#include "core/util/log.h"
#include "ui/app_state.h"

namespace pd::ui {

std::string export_path_for_format(const std::string& out, int format) {
  std::filesystem::path p(out.empty() ? "outfit" : out);
  p.replace_extension("." + export_format_name(ExportFormat(std::clamp(format, 0, 2))));
  return p.string();
}

void start_export(AppState& s) {
  ExportRun& e = s.exporter;
  if (e.job.running()) throw_error("export", "an export is already running");
  if (s.session.dir.empty()) throw_error("export", "open a fit session first (Input step, or --session DIR)");
  if (e.out.empty()) throw_error("export", "choose an output file");
  ExportOptions o;
  o.session = s.session.dir;
  o.appearance = e.appearance;
  o.format = ExportFormat(std::clamp(e.format, 0, 2));
  o.out = e.out;
  o.fps = e.fps;
  if (e.use_sequence && o.format == ExportFormat::Glb) {
    const PoseSequence& seq = s.sequence.sequence;
    if (s.sequence.loaded_path.empty() || seq.frames.empty())
      throw_error("export", "load a pose sequence first (Pose & Shape step)");
    if (seq.frames.size() > 10000)
      throw_error("export", std::to_string(seq.frames.size()) + " frames; a glb animation takes at most 10000");
    o.frames = seq.frames;
    for (BodyParams& f : o.frames) f.betas = s.session.body.betas;  // the fitted person's shape
    o.fps = seq.fps;
  } else {
    o.frames = export_pose_frames(s.session.body, e.pose, o.format == ExportFormat::Glb ? std::max(e.frames, 1) : 1);
  }
  e.last_error.clear();
  e.reported = false;
  s.steps[Step::Export] = StepState::Running;
  e.job.start("export", [&e, o](JobContext& ctx) { e.pending_summary = export_session(o, &ctx).dump(); });
}

void update_export(AppState& s) {
  ExportRun& e = s.exporter;
  if (e.reported || e.job.running()) return;
  e.reported = true;
  switch (e.job.state()) {
    case Job::State::Done: {
      const nlohmann::json j = nlohmann::json::parse(e.pending_summary);
      char line[512];
      std::snprintf(line, sizeof line, "%s: %d frame(s), %d points (%s colours), mesh %d vertices / %d faces, %.1f s",
                    j.value("out", std::string()).c_str(), j.value("frames", 0), j.value("points", 0),
                    j.value("colors", std::string()).c_str(), j.value("mesh_vertices", 0), j.value("mesh_faces", 0),
                    j.value("seconds", 0.0));
      e.last_summary = line;
      s.steps[Step::Export] = StepState::Done;
      log_info("exported ", e.out);
      break;
    }
    case Job::State::Failed:
      e.last_error = e.job.error();
      s.steps[Step::Export] = StepState::NotStarted;
      report_error(s, "Exporting " + e.out, e.last_error);
      break;
    default:
      s.steps[Step::Export] = StepState::NotStarted;
      break;
  }
}

bool export_running(const AppState& s) { return s.exporter.job.running(); }

}  // namespace pd::ui
