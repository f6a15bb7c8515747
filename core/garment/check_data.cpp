#include "core/garment/check_data.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>

#include "core/body/body.h"
#include "core/body/body_model.h"
#include "core/garment/dataset_io.h"
#include "core/garment/templates.h"
#include "core/garment/mesh_collider.h"
#include "core/util/error.h"

namespace pd {

nlohmann::json check_garment_dataset(const std::string& dir, const CheckDataOptions& opt) {
  DatasetInfo info = read_dataset_info(dir);
  size_t n_out = info.outfit_ids.size();
  if (opt.max_outfits > 0) n_out = std::min(n_out, static_cast<size_t>(opt.max_outfits));
  std::map<std::string, std::unique_ptr<Body>> bodies;
  std::mutex mu;
  auto get_body = [&](const std::string& name) -> const Body& {
    std::lock_guard<std::mutex> lock(mu);
    std::string path = !opt.body_path.empty() ? opt.body_path : (name.empty() || name == "default") ? default_body_path() : name;
    auto it = bodies.find(path);
    if (it == bodies.end()) it = bodies.emplace(path, std::make_unique<Body>(path)).first;
    return *it->second;
  };

  struct Acc {
    long samples = 0, vertices = 0, penetrating = 0, nan = 0, hem_checked = 0, hem_ok = 0, points = 0;
    long faces = 0, degenerate_faces = 0;
    std::vector<std::string> no_faces;  // outfits whose rest mesh has no faces
    double max_stretch = 0, hem_margin_min = 1e9;
    std::vector<float> stretch_hist;  // per-sample max stretch
    std::string worst;                // "outfit/pose class" of the largest stretch
    std::map<std::string, long> classes, class_pen, class_verts;
  };
  std::vector<Acc> per(n_out);
  std::vector<std::string> errors(n_out);
  at::parallel_for(0, static_cast<int64_t>(n_out), 1, [&](int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) {
      Acc& a = per[i];
      try {
        OutfitData o = read_outfit(dir, info.outfit_ids[i], true, true);
        a.classes[o.garment_class] += 1;
        const Body* body = nullptr;
        // CLOTH3D imports name "smpl" (not shipped): their body checks need --body.
        if (!opt.body_path.empty() || (o.body_path != "cloth3d" && o.body_path != "smpl" && o.body_path != "none"))
          body = &get_body(o.body_path);
        // Rest-mesh faces: none at all, or degenerate ones (a repeated vertex, zero area),
        // make the stretch check meaningless and break surface sampling.
        const int nf = o.rest.num_faces();
        a.faces += nf;
        if (nf == 0) a.no_faces.push_back(o.id);
        for (int f = 0; f < nf; ++f) {
          const int32_t* t = &o.rest.faces[3 * f];
          const float* p0 = &o.rest.vertices[3 * t[0]];
          const float* p1 = &o.rest.vertices[3 * t[1]];
          const float* p2 = &o.rest.vertices[3 * t[2]];
          const double ux = p1[0] - p0[0], uy = p1[1] - p0[1], uz = p1[2] - p0[2];
          const double vx = p2[0] - p0[0], vy = p2[1] - p0[1], vz = p2[2] - p0[2];
          const double cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
          const double area2 = std::sqrt(cx * cx + cy * cy + cz * cz);  // twice the area, m^2
          a.degenerate_faces += t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || !(area2 > 1e-12);
        }
        std::vector<int32_t> edges = mesh_edges(o.rest.faces);
        std::vector<float> rest_len(edges.size() / 2);
        for (size_t k = 0; k < rest_len.size(); ++k) {
          const float* p = &o.rest.vertices[3 * edges[2 * k]];
          const float* q = &o.rest.vertices[3 * edges[2 * k + 1]];
          rest_len[k] = std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
        }
        std::vector<int32_t> faces;
        if (body) faces.assign(body->faces().begin(), body->faces().end());
        MeshCollider col;
        const bool skirtlike = outfit_has_hem(o.garment_class);
        for (const auto& s : o.samples) {
          ++a.samples;
          for (float v : s.pose) a.nan += !std::isfinite(v);
          for (float v : s.betas) a.nan += !std::isfinite(v);
          for (float v : s.trans) a.nan += !std::isfinite(v);
          for (float v : s.vertices) a.nan += !std::isfinite(v);
          for (float v : s.points) a.nan += !std::isfinite(v);
          a.points += static_cast<long>(s.points.size() / 3);
          const int nv = static_cast<int>(s.vertices.size() / 3);
          a.vertices += nv;
          a.class_verts[o.garment_class] += nv;
          float ms = 0;
          for (size_t k = 0; k < rest_len.size(); ++k) {
            const float* p = &s.vertices[3 * edges[2 * k]];
            const float* q = &s.vertices[3 * edges[2 * k + 1]];
            float len = std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
            if (rest_len[k] > 1e-9f) ms = std::max(ms, len / rest_len[k] - 1.0f);
          }
          if (ms > a.max_stretch || a.worst.empty())
            a.worst = o.id + "/" + std::to_string(a.samples - 1) + " " + o.garment_class;
          a.max_stretch = std::max(a.max_stretch, static_cast<double>(ms));
          a.stretch_hist.push_back(ms);
          if (!body) continue;
          BodyParams bp;
          bp.pose = s.pose;
          bp.betas = s.betas;
          bp.trans = s.trans;
          PosedBody pb = body->pose(bp);
          col.build(pb.vertices.data(), static_cast<int>(pb.vertices.size() / 3), faces, 0.05f);
          long pen = 0;
          for (int v = 0; v < nv; ++v) {
            SurfaceHit hit;
            if (col.closest(&s.vertices[3 * v], hit) && hit.signed_dist < -opt.depth) ++pen;
          }
          a.penetrating += pen;
          a.class_pen[o.garment_class] += pen;
          if (skirtlike && s.standing && !o.hem_vertices.empty()) {
            double hy = 0;
            for (int32_t h : o.hem_vertices) hy += s.vertices[3 * h + 1];
            hy /= o.hem_vertices.size();
            const double hip = 0.5 * (pb.joints[3 * 1 + 1] + pb.joints[3 * 2 + 1]);
            ++a.hem_checked;
            a.hem_ok += hy < hip;
            a.hem_margin_min = std::min(a.hem_margin_min, hip - hy);
          }
        }
      } catch (const std::exception& ex) {
        errors[i] = ex.what();
      }
    }
  });
  for (const auto& e : errors)
    if (!e.empty()) throw Error(e);
  Acc t;
  for (auto& a : per) {
    t.samples += a.samples;
    t.vertices += a.vertices;
    t.penetrating += a.penetrating;
    t.nan += a.nan;
    t.points += a.points;
    t.hem_checked += a.hem_checked;
    t.hem_ok += a.hem_ok;
    t.faces += a.faces;
    t.degenerate_faces += a.degenerate_faces;
    t.no_faces.insert(t.no_faces.end(), a.no_faces.begin(), a.no_faces.end());
    if (a.max_stretch > t.max_stretch || t.worst.empty()) t.worst = a.worst;
    t.max_stretch = std::max(t.max_stretch, a.max_stretch);
    t.hem_margin_min = std::min(t.hem_margin_min, a.hem_margin_min);
    t.stretch_hist.insert(t.stretch_hist.end(), a.stretch_hist.begin(), a.stretch_hist.end());
    for (auto& [k, v] : a.classes) t.classes[k] += v;
    for (auto& [k, v] : a.class_pen) t.class_pen[k] += v;
    for (auto& [k, v] : a.class_verts) t.class_verts[k] += v;
  }
  nlohmann::json j;
  j["dataset"] = dir;
  j["split"] = info.split;
  j["outfits"] = n_out;
  j["samples"] = t.samples;
  j["classes"] = t.classes;
  j["points_per_sample"] = t.samples ? t.points / t.samples : 0;
  j["penetration_depth_m"] = opt.depth;
  j["penetration_frac"] = t.vertices ? static_cast<double>(t.penetrating) / t.vertices : 0.0;
  nlohmann::json pc = nlohmann::json::object();
  for (auto& [k, v] : t.class_verts) pc[k] = v ? static_cast<double>(t.class_pen[k]) / v : 0.0;
  j["penetration_frac_by_class"] = pc;
  j["max_stretch"] = t.max_stretch;
  std::sort(t.stretch_hist.begin(), t.stretch_hist.end());
  j["sample_max_stretch_median"] = t.stretch_hist.empty() ? 0.0 : t.stretch_hist[t.stretch_hist.size() / 2];
  j["max_stretch_sample"] = t.worst;  // outfit/pose-index class
  j["samples_over_stretch_target"] =
      std::count_if(t.stretch_hist.begin(), t.stretch_hist.end(), [](float v) { return v > 0.10f; });
  j["nan_count"] = t.nan;
  j["hem_checked_samples"] = t.hem_checked;
  j["hem_below_hips_frac"] = t.hem_checked ? static_cast<double>(t.hem_ok) / t.hem_checked : 1.0;
  j["hem_min_margin_m"] = t.hem_checked ? t.hem_margin_min : 0.0;
  j["faces"] = t.faces;
  j["degenerate_faces"] = t.degenerate_faces;
  j["outfits_without_faces"] = t.no_faces;
  std::vector<std::string> failures;
  if (n_out == 0) failures.push_back("the outfit list is empty");
  if (n_out > 0 && t.samples == 0) failures.push_back("no samples");
  if (t.nan > 0) failures.push_back(std::to_string(t.nan) + " NaN or infinite values (poses, vertices or points)");
  if (!t.no_faces.empty())
    failures.push_back(std::to_string(t.no_faces.size()) + " outfit(s) whose rest mesh has no faces (first: " +
                       t.no_faces.front() + ")");
  if (t.degenerate_faces > 0)
    failures.push_back(std::to_string(t.degenerate_faces) + " degenerate rest-mesh faces (repeated vertex or zero area)");
  if (!(j["penetration_frac"].get<double>() <= 0.01)) failures.push_back("penetration_frac above 0.01");
  if (!(t.max_stretch <= 0.10)) failures.push_back("max_stretch above 0.10");
  if (t.hem_checked > 0 && t.hem_ok != t.hem_checked) failures.push_back("hems above the hips");
  j["targets"] = {{"penetration_frac", 0.01}, {"max_stretch", 0.10},       {"nan_count", 0},
                  {"hem_below_hips_frac", 1.0}, {"degenerate_faces", 0}, {"samples", ">= 1"}};
  j["failures"] = failures;
  j["pass"] = failures.empty();
  return j;
}

}  // namespace pd
