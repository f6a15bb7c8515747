// `pointdrape export` and GUI step 9: a fit session's outfit re-draped on a pose (or a sequence of
// poses) and written for other tools (docs/FORMATS.md "Export"):
//  * ply - the outfit points with PCA normals oriented away from the body (point_normals.h) and
//    colours (point_colors.h: the appearance's neural render, else the class colour);
//  * obj - the outfit mesh reconstructed from the points (outfit_mesh.h: Poisson + density trim);
//  * glb - the skinned body, the points and the mesh (gltf_export.h); with several frames an
//    animation whose frames carry the re-draped outfit (morph targets).
// The first frame is what ply and obj write. Every file is written atomically (temp + rename):
// a failing export leaves an existing file as it was. Torch-free interface.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/body/body.h"
#include "core/export/outfit_mesh.h"
#include "core/util/job.h"

namespace pd {

enum class ExportFormat { Ply, Obj, Glb };
// "ply" | "obj" | "glb" (pd::Error naming `where` otherwise) and back.
ExportFormat parse_export_format(const std::string& name, const std::string& where = "--format");
std::string export_format_name(ExportFormat f);
// The format of an output path by its extension (.ply/.obj/.glb); pd::Error naming the path.
ExportFormat export_format_of_path(const std::string& path);

struct ExportOptions {
  std::string session;     // fit session folder (core/fit/fit_session.h)
  std::string appearance;  // appearance file (.pt) for the point colours; "" = class colour
  std::string model;       // draping model; "" = the session's
  std::vector<BodyParams> frames;  // poses to drape on; empty = the session's fitted pose
  double fps = 30.0;               // of the glb animation
  ExportFormat format = ExportFormat::Ply;
  std::string out;
  OutfitMeshOptions mesh;
  int color_views = 4;             // appearance colours: views around the body
};

// Frames f = 0..count-1 from `from` to `to`: pose (axis-angle per joint) and trans interpolated
// linearly by f / (count - 1) (count 1: just `to`), betas from `to`.
std::vector<BodyParams> pose_ramp(const BodyParams& from, const BodyParams& to, int count);

// The frames of `pose`, the shape and trans of `fitted` kept: "" = the fitted pose, a preset name
// (core/body/body.h pose_preset) or a pose file (.json, load_pose_file; its pose and trans). With
// count > 1 a ramp from the rest pose (all joint rotations zero) to it over `count` frames.
std::vector<BodyParams> export_pose_frames(const BodyParams& fitted, const std::string& pose, int count = 1);

// Writes options.out; JSON summary {out, format, frames, points, mesh_vertices, mesh_faces, colors
// ("appearance" or "class:<name>"), seconds}. Progress and cancel through ctx.
nlohmann::json export_session(const ExportOptions& options, JobContext* ctx = nullptr);

// Carries a mesh with its points: each vertex moves by the inverse-distance-weighted mean
// displacement (to_points - from_points, index by index) of its 4 nearest `from_points`.
std::vector<float> follow_points(const std::vector<float>& mesh_vertices, const std::vector<float>& from_points,
                                 const std::vector<float>& to_points);

}  // namespace pd
