// The session export (see export.h).
#include "core/export/export.h"

#include <chrono>
#include <cmath>
#include <filesystem>

#include "core/body/body_model.h"
#include "core/export/gltf_export.h"
#include "core/export/point_colors.h"
#include "core/export/point_normals.h"
#include "core/fit/body_params_check.h"
#include "core/fit/fit_session.h"
#include "core/fit/outfit_drape.h"
#include "core/io/obj.h"
#include "core/io/ply.h"
#include "core/util/error.h"
#include "core/util/log.h"

namespace fs = std::filesystem;

namespace pd {

ExportFormat parse_export_format(const std::string& name, const std::string& where) {
  if (name == "ply") return ExportFormat::Ply;
  if (name == "obj") return ExportFormat::Obj;
  if (name == "glb") return ExportFormat::Glb;
  throw_error(where, "expected ply, obj or glb, got '" + name + "'");
}

std::string export_format_name(ExportFormat f) {
  switch (f) {
    case ExportFormat::Ply: return "ply";
    case ExportFormat::Obj: return "obj";
    case ExportFormat::Glb: return "glb";
  }
  return "ply";
}

ExportFormat export_format_of_path(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  if (!ext.empty()) ext = ext.substr(1);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return parse_export_format(ext, path);
}

std::vector<BodyParams> pose_ramp(const BodyParams& from, const BodyParams& to, int count) {
  if (count < 1) throw_error("--frames", "expected at least 1 frame");
  std::vector<BodyParams> frames(count, to);
  for (int f = 0; f < count; ++f) {
    const float a = count == 1 ? 1.0f : float(f) / float(count - 1);
    for (size_t i = 0; i < to.pose.size(); ++i) frames[f].pose[i] = (1 - a) * from.pose[i] + a * to.pose[i];
    for (int d = 0; d < 3; ++d) frames[f].trans[d] = (1 - a) * from.trans[d] + a * to.trans[d];
  }
  return frames;
}

std::vector<BodyParams> export_pose_frames(const BodyParams& fitted, const std::string& pose, int count) {
  BodyParams target = fitted;
  if (!pose.empty()) {
    const bool file = fs::path(pose).extension() == ".json";
    const BodyParams p = file ? load_pose_file(pose) : pose_preset(pose);
    target.pose = p.pose;
    if (file) target.trans = p.trans;
  }
  if (count == 1) return {target};
  BodyParams rest = target;
  rest.pose.fill(0.0f);
  return pose_ramp(rest, target, count);
}

std::vector<float> follow_points(const std::vector<float>& mesh_vertices, const std::vector<float>& from,
                                 const std::vector<float>& to) {
  if (from.size() != to.size() || from.empty()) throw_error("follow points", "the two point sets must match, N*3");
  PointIndex index(from);
  std::vector<float> out(mesh_vertices.size());
  std::vector<uint32_t> ids;
  std::vector<float> d2;
  for (size_t v = 0; v < mesh_vertices.size() / 3; ++v) {
    index.nearest(&mesh_vertices[3 * v], 4, ids, d2);
    double wsum = 0, disp[3] = {0, 0, 0};
    for (size_t k = 0; k < ids.size(); ++k) {
      const double w = 1.0 / (std::sqrt(double(d2[k])) + 1e-4);
      wsum += w;
      for (int d = 0; d < 3; ++d) disp[d] += w * (to[3 * ids[k] + d] - from[3 * ids[k] + d]);
    }
    for (int d = 0; d < 3; ++d) out[3 * v + d] = mesh_vertices[3 * v + d] + float(disp[d] / wsum);
  }
  return out;
}

namespace {

void report(JobContext* ctx, long step, long total, const std::string& what) {
  if (!ctx) return;
  ctx->check_cancelled();
  ctx->report(step, total, 0.0, what);
}

}  // namespace

nlohmann::json export_session(const ExportOptions& o, JobContext* ctx) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o.out.empty()) throw_error("--out", "an output file is needed");
  if (o.session.empty()) throw_error("--session", "a session folder is needed");
  const FitSession s = load_session(o.session);
  if (s.code.empty()) throw_error(o.session, "the session has no fitted outfit code (run `fit` with the outfit)");
  std::vector<BodyParams> frames = o.frames.empty() ? std::vector<BodyParams>{s.body} : o.frames;
  if (o.format != ExportFormat::Glb && frames.size() > 1) frames.resize(1);
  for (size_t f = 0; f < frames.size(); ++f) check_body_params(frames[f], "export frame " + std::to_string(f));
  const bool need_mesh = o.format != ExportFormat::Ply;
  const long total = long(frames.size()) + 3 + (need_mesh ? 1 : 0);
  long step = 0;
  report(ctx, step, total, "loading the body and the draping model");

  torch::NoGradGuard ng;
  Body body(s.body_path.empty() ? default_body_path() : s.body_path);
  std::string model_path = o.model;
  if (model_path.empty())
    model_path = s.model_source.rfind("untrained:", 0) == 0 ? s.model_source.substr(10) : s.model_source;
  OutfitModel model = load_outfit_model(model_path, body.path());

  // The outfit on every frame.
  std::vector<std::vector<float>> points(frames.size());
  for (size_t f = 0; f < frames.size(); ++f) {
    report(ctx, ++step, total, "draping frame " + std::to_string(f + 1) + " of " + std::to_string(frames.size()));
    points[f] = drape_outfit(model, body, frames[f], s.code);
  }
  const PosedBody posed0 = body.pose(frames[0]);
  const std::vector<float> normals =
      estimate_normals(points[0], o.mesh.normal_neighbours, outward_from_body(points[0], posed0.vertices, posed0.normals));

  // Colours.
  report(ctx, ++step, total, o.appearance.empty() ? "class colour" : "colouring from the appearance");
  std::vector<uint8_t> rgb;
  std::string colors;
  const std::string outfit_class = outfit_class_in_model(model.source, s.code);
  const std::array<uint8_t, 3> class_rgb = outfit_class_color(outfit_class);
  if (!o.appearance.empty()) {
    AppearanceColors ac = appearance_point_colors(o.appearance, body.path(), model_path, frames[0], o.color_views);
    if (ac.rgb.size() != points[0].size())
      throw_error(o.appearance, "colours " + std::to_string(ac.rgb.size() / 3) + " points; the outfit has " +
                                    std::to_string(points[0].size() / 3));
    rgb = std::move(ac.rgb);
    colors = "appearance";
  } else {
    rgb.resize(points[0].size());
    for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = class_rgb[i % 3];
    colors = "class:" + (outfit_class.empty() ? std::string("unknown") : outfit_class);
  }

  // Mesh.
  TriMesh mesh;
  if (need_mesh) {
    report(ctx, ++step, total, "reconstructing the outfit mesh");
    mesh = reconstruct_outfit_mesh(points[0], normals, o.mesh);
    if (mesh.num_faces() == 0) throw_error("mesh reconstruction", "no triangle is left after the density trim");
  }

  report(ctx, ++step, total, "writing " + o.out);
  const std::string comment = "PointDrape outfit mesh of " + fs::path(o.session).filename().string() +
                              " (metres, body world frame)";
  switch (o.format) {
    case ExportFormat::Ply: {
      PlyCloud cloud;
      cloud.points = points[0];
      cloud.normals = normals;
      cloud.rgb = rgb;
      write_ply(o.out, cloud);
      break;
    }
    case ExportFormat::Obj: write_obj(o.out, mesh, comment); break;
    case ExportFormat::Glb: {
      GlbScene g;
      BodyParams rest;
      rest.betas = frames[0].betas;
      const PosedBody bind = body.pose(rest);
      g.body.bind_vertices = bind.vertices;
      g.body.bind_normals = bind.normals;
      g.body.faces = body.faces();
      g.body.rest_joints = bind.joints;
      torch::Tensor w = body.model().weights.to(torch::kFloat).contiguous();
      if (w.dim() != 2 || w.size(1) != kNumJoints) throw_error(body.path(), "skinning weights must be (V,24)");
      g.body.weights.assign(w.data_ptr<float>(), w.data_ptr<float>() + w.numel());
      g.frames = frames;
      g.fps = o.fps;
      g.outfit.points = points;
      g.outfit.normals = normals;
      g.outfit.rgb = rgb;
      g.outfit.mesh = mesh;
      g.outfit.mesh_vertices.push_back(mesh.vertices);
      for (size_t f = 1; f < frames.size(); ++f)
        g.outfit.mesh_vertices.push_back(follow_points(mesh.vertices, points[0], points[f]));
      // The mesh's material: the mean point colour.
      double mean[3] = {0, 0, 0};
      for (size_t i = 0; i < rgb.size(); ++i) mean[i % 3] += srgb_to_linear(rgb[i]) / double(rgb.size() / 3);
      g.outfit.mesh_color = {float(mean[0]), float(mean[1]), float(mean[2])};
      write_glb(o.out, g);
      break;
    }
  }
  report(ctx, ++step, total, "done");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  log_info("export: " + o.out + " (" + export_format_name(o.format) + ", " + std::to_string(frames.size()) + " frames)");
  return {{"out", o.out},
          {"format", export_format_name(o.format)},
          {"frames", frames.size()},
          {"points", points[0].size() / 3},
          {"mesh_vertices", mesh.num_vertices()},
          {"mesh_faces", mesh.num_faces()},
          {"colors", colors},
          {"seconds", seconds}};
}

}  // namespace pd
