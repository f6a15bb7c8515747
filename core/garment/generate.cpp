#include "core/garment/generate.h"

#include <ATen/Parallel.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <mutex>
#include <optional>
#include <random>
#include <thread>

#include "core/body/body.h"
#include "core/body/body_model.h"
#include "core/garment/pose_sequences.h"
#include "core/garment/templates.h"
#include "core/util/error.h"
#include "core/util/job.h"
#include "core/util/log.h"
#include "core/util/parallel.h"
#include "core/util/runtime.h"

namespace pd {

namespace {
uint64_t splitmix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}
float jf(const nlohmann::json& j, const char* k, float d) { return j.contains(k) ? j[k].get<float>() : d; }
int ji(const nlohmann::json& j, const char* k, int d) { return j.contains(k) ? j[k].get<int>() : d; }

// Sequence mix: "random" more often, the scripted ones equally.
std::string pick_sequence(std::mt19937_64& rng) {
  const auto& names = pose_sequence_names();
  std::vector<double> w(names.size(), 1.0);
  w.back() = 2.0;
  std::discrete_distribution<int> d(w.begin(), w.end());
  return names[d(rng)];
}

// An outfit drawn but not simulated: body shape, class, template parameters, rest mesh.
// `rng` continues with the draws generate() makes next (the pose sequence).
struct OutfitDraw {
  std::mt19937_64 rng;
  BodyParams bp;
  TemplateBody tb;
  std::string cls;
  nlohmann::json params;
  GarmentBuild g;
};

// Outfits whose rest mesh has fewer vertices are redrawn.
constexpr int kMinOutfitVertices = 1000;

OutfitDraw draw_outfit(const GarmentGenerator& gen, uint64_t effective_seed, int index, int attempt,
                       const std::string& only_class) {
  OutfitDraw d;
  d.rng.seed(splitmix(effective_seed ^ splitmix(static_cast<uint64_t>(index) * 1000003ull + attempt)));
  const nlohmann::json& bc = gen.config.at("body");
  const double beta_sigma = bc.value("betas_sigma", 1.0), beta_clip = bc.value("betas_clip", 2.0);
  const int num_betas = std::min(10, std::min(bc.value("num_betas", 10), gen.body->num_betas()));
  std::normal_distribution<double> N(0.0, beta_sigma);
  for (int k = 0; k < num_betas; ++k) d.bp.betas[k] = static_cast<float>(std::clamp(N(d.rng), -beta_clip, beta_clip));
  PosedBody rest = gen.body->pose(d.bp);
  d.tb.vertices = rest.vertices;
  d.tb.faces.assign(gen.body->faces().begin(), gen.body->faces().end());
  d.tb.parts = gen.body->parts();
  d.tb.joints = rest.joints;
  d.cls = only_class.empty() ? sample_outfit_class(gen.config, d.rng) : only_class;
  d.params = sample_outfit_params(d.cls, gen.config, d.rng);
  d.g = build_outfit(d.params, d.tb);
  return d;
}
}  // namespace

uint64_t split_seed(uint64_t seed, const std::string& split) {
  uint64_t h = 1469598103934665603ull;
  for (char c : split) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  return splitmix(seed ^ splitmix(h));
}

ClothParams cloth_params_from_json(const nlohmann::json& s) {
  ClothParams p;
  p.fps = jf(s, "fps", p.fps);
  p.substeps = ji(s, "substeps", p.substeps);
  p.stretch_compliance = jf(s, "stretch_compliance", p.stretch_compliance);
  p.bend_compliance = jf(s, "bend_compliance", p.bend_compliance);
  p.density = jf(s, "density", p.density);
  p.damping = jf(s, "damping", p.damping);
  p.thickness = jf(s, "thickness", p.thickness);
  p.friction = jf(s, "friction", p.friction);
  p.max_velocity = jf(s, "max_velocity", p.max_velocity);
  p.search_radius = jf(s, "search_radius", p.search_radius);
  p.attach_stiffness = jf(s, "attach_stiffness", p.attach_stiffness);
  if (p.fps <= 0 || p.substeps < 1 || p.thickness < 0 || p.search_radius <= p.thickness)
    throw_error("garments config 'sim'", "expected fps > 0, substeps >= 1, 0 <= thickness < search_radius");
  return p;
}

GarmentGenerator::GarmentGenerator(const std::string& config_path, const std::string& body_path) {
  config = load_garment_config(config_path);
  sim = cloth_params_from_json(config.at("sim"));
  body_name = body_path.empty() ? "default" : body_path;
  body = std::make_unique<Body>(body_path.empty() ? default_body_path() : body_path);
}

GarmentGenerator::~GarmentGenerator() = default;

nlohmann::json GarmentGenerator::outfit_params(uint64_t effective_seed, int index, const std::string& only_class) const {
  for (int attempt = 0; attempt < 5; ++attempt) {
    OutfitDraw d = draw_outfit(*this, effective_seed, index, attempt, only_class);
    if (d.g.mesh.num_vertices() < kMinOutfitVertices) continue;
    d.params["betas"] = std::vector<float>(d.bp.betas.begin(), d.bp.betas.end());
    return d.params;
  }
  throw_error("outfit " + std::to_string(index), "no valid outfit after 5 attempts");
}

OutfitData GarmentGenerator::generate(uint64_t effective_seed, int index, int poses, const std::string& only_class,
                                      const std::string& only_sequence,
                                      const std::vector<std::array<float, 72>>& pose_override) const {
  if (!pose_override.empty() && static_cast<int>(pose_override.size()) != poses)
    throw_error("GarmentGenerator::generate", "pose_override needs one pose per sample");
  const nlohmann::json& sched = config.at("schedule");
  const int rest_frames = ji(sched, "rest_settle_frames", 90);
  const int trans_frames = ji(sched, "transition_frames", 24);
  const int settle_frames = ji(sched, "settle_frames", 20);
  const float settle_damping = jf(sched, "settle_damping", 8.0f);
  const int relax_it = ji(sched, "relax_iterations", 12);
  const float strain_limit = jf(sched, "strain_limit", 0.08f);
  const int strain_it = ji(sched, "strain_iterations", 1000);
  const float max_step = jf(sched, "max_body_step_m", 0.01f);
  const int max_trans_frames = ji(sched, "max_transition_frames", 120);
  // "sequence": each pose is reached from the previous one (the drape carries
  // its history); "rest": each pose is reached from the rest-settled state, so
  // a sample depends on its pose and the outfit only.
  const std::string history = sched.value("history", std::string("sequence"));
  if (history != "sequence" && history != "rest")
    throw_error("garments config 'schedule.history'", "expected \"sequence\" or \"rest\", got \"" + history + "\"");
  for (int attempt = 0; attempt < 5; ++attempt) {
    OutfitDraw d = draw_outfit(*this, effective_seed, index, attempt, only_class);
    if (d.g.mesh.num_vertices() < kMinOutfitVertices) continue;
    std::mt19937_64& rng = d.rng;
    const BodyParams& bp = d.bp;
    const TemplateBody& tb = d.tb;
    const std::string& cls = d.cls;
    nlohmann::json& params = d.params;
    const GarmentBuild& g = d.g;

    ClothSim cloth(g.mesh, sim);
    cloth.set_body(tb.vertices, tb.faces);
    cloth.set_extra_thickness(g.extra_thickness);
    cloth.attach_to_body(g.attached, -1.0f, sim.thickness + 0.006f);
    const int bound_waist = cloth.num_attached();
    cloth.attach_to_body(g.shoulder, 0.7f, 0.015f);
    log_debug("outfit ", index, " (", cls, "): ", bound_waist, " waist and ", cloth.num_attached() - bound_waist, " of ",
              g.shoulder.size(), " shoulder-seam vertices bound to the body");
    const float base_damping = sim.damping;
    cloth.set_damping(settle_damping);
    for (int f = 0; f < rest_frames; ++f) cloth.step();
    std::optional<ClothSim> rest_state;
    if (history == "rest") rest_state = cloth;

    OutfitData o;
    char id[16];
    std::snprintf(id, sizeof id, "%05d", index);
    o.id = id;
    o.garment_class = cls;
    params["betas"] = std::vector<float>(bp.betas.begin(), bp.betas.end());
    o.body_path = body_name;
    o.rest = g.mesh;
    o.pieces = g.pieces;
    o.hem_vertices = g.hem;

    const std::string seq = only_sequence.empty() ? pick_sequence(rng) : only_sequence;
    params["sequence"] = seq;
    o.params_json = params.dump();
    std::vector<SequencePose> keys = make_pose_sequence(seq, poses, rng);
    for (size_t k = 0; k < pose_override.size(); ++k) keys[k].pose = pose_override[k];
    std::array<float, 72> prev{};
    bool ok = true;
    for (int k = 0; k < poses && ok; ++k) {
      if (history == "rest") {
        cloth = *rest_state;
        prev = {};
      }
      cloth.set_damping(base_damping);
      // Enough frames that no body vertex moves more than max_step per frame
      // (the contact search radius must see the body coming).
      int frames = trans_frames;
      {
        BodyParams a = bp, b = bp;
        a.pose = prev;
        b.pose = keys[k].pose;
        PosedBody pa = body->pose(a), pb = body->pose(b);
        float maxd = 0;
        for (size_t v = 0; v + 2 < pa.vertices.size(); v += 3) {
          float dx = pa.vertices[v] - pb.vertices[v], dy = pa.vertices[v + 1] - pb.vertices[v + 1],
                dz = pa.vertices[v + 2] - pb.vertices[v + 2];
          maxd = std::max(maxd, dx * dx + dy * dy + dz * dz);
        }
        frames = std::clamp(static_cast<int>(std::ceil(std::sqrt(maxd) / max_step)), trans_frames, max_trans_frames);
      }
      for (int f = 1; f <= frames; ++f) {
        const float t = static_cast<float>(f) / frames;
        const float s = t * t * (3 - 2 * t);
        BodyParams q = bp;
        for (int c = 0; c < 72; ++c) q.pose[c] = prev[c] + s * (keys[k].pose[c] - prev[c]);
        PosedBody pb = body->pose(q);
        cloth.step(&pb.vertices);
      }
      cloth.set_damping(settle_damping);
      for (int f = 0; f < settle_frames; ++f) cloth.step();
      cloth.relax(relax_it);
      cloth.limit_strain(strain_limit, strain_it);
      prev = keys[k].pose;
      PoseSampleData s;
      s.pose = keys[k].pose;
      s.betas = bp.betas;
      s.vertices = cloth.positions();
      for (float v : s.vertices)
        if (!std::isfinite(v)) ok = false;
      s.points = sample_surface(s.vertices, g.mesh.faces, kDatasetPoints, splitmix(effective_seed + 7919ull * index + k));
      s.sequence = seq;
      s.standing = keys[k].standing;
      o.samples.push_back(std::move(s));
    }
    if (!ok) {
      log_warning("outfit ", index, ": simulation produced non-finite positions, resampling");
      continue;
    }
    return o;
  }
  throw_error("make-garments outfit " + std::to_string(index), "no valid outfit after 5 attempts");
}

nlohmann::json bench_garments(const std::string& outfit_class, int vertices, int samples,
                              const std::string& config_path, const std::string& body_path) {
  GarmentGenerator gen(config_path, body_path);
  gen.config["target_vertices"] = {vertices, vertices};
  const int prev = at::get_num_threads();
  at::set_num_threads(1);
  auto thread_cpu = [] {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
  };
  double cpu1 = 0, cpu2 = 0;
  auto time_run = [&](int poses, OutfitData& o, double& cpu) {
    auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu();
    o = gen.generate(split_seed(1, "bench"), 0, poses, outfit_class);
    cpu = thread_cpu() - c0;
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  OutfitData o1, o2;
  const double t1 = time_run(1, o1, cpu1);
  const double t2 = time_run(1 + samples, o2, cpu2);
  at::set_num_threads(prev);
  const nlohmann::json& sc = gen.config.at("schedule");
  const int frames_per_sample = sc.value("transition_frames", 24) + sc.value("settle_frames", 20);
  const double per_sample = (t2 - t1) / samples;
  nlohmann::json j;
  j["benchmark"] = "garments";
  j["class"] = outfit_class;
  j["vertices"] = o2.rest.num_vertices();
  j["faces"] = o2.rest.num_faces();
  j["threads"] = 1;
  j["substeps"] = gen.sim.substeps;
  j["min_frames_per_sample"] = frames_per_sample;  // transitions get more frames for large moves
  j["rest_settle_frames"] = sc.value("rest_settle_frames", 90);
  j["seconds_per_sample"] = per_sample;
  j["cpu_seconds_per_sample"] = (cpu2 - cpu1) / samples;
  j["samples_per_cpu_second"] = samples / std::max(cpu2 - cpu1, 1e-9);
  j["samples_per_second_per_core"] = 1.0 / per_sample;
  j["outfit_seconds"] = t2;
  j["samples_per_second_per_core_with_rest_settle"] = (1 + samples) / t2;
  return j;
}

void make_garments(const MakeGarmentsOptions& opt, JobContext* ctx) {
  if (opt.out.empty()) throw_error("make-garments --out", "an output folder is required");
  if (opt.outfits < 1 || opt.poses < 1) throw_error("make-garments", "--outfits and --poses must be >= 1");
  if (opt.split != "train" && opt.split != "val" && opt.split != "holdout")
    throw_error("make-garments --split", "expected train, val or holdout, got '" + opt.split + "'");
  GarmentGenerator gen(opt.config_path, opt.body_path);
  const uint64_t eff = split_seed(opt.seed, opt.split);
  std::filesystem::create_directories(opt.out);
  const int threads = std::max(1, opt.threads > 0 ? opt.threads : runtime_threads());
  const int prev_threads = at::get_num_threads();
  if (threads > 1) at::set_num_threads(1);  // parallel over outfits instead
  std::atomic<int> done{0};
  try {
    run_parallel_tasks(
        opt.outfits, threads,
        [&](int i) {
          char id[16];
          std::snprintf(id, sizeof id, "%05d", i);
          const bool exists = std::filesystem::exists(opt.out + "/" + id + "/outfit.json");
          if (!(opt.resume && exists)) {
            OutfitData o = gen.generate(eff, i, opt.poses, opt.only_class);
            write_outfit(opt.out, o);
          }
          int d = ++done;
          if (ctx) ctx->report(d, opt.outfits, 0.0, std::string("outfit ") + id);
        },
        ctx);
  } catch (...) {
    if (threads > 1) at::set_num_threads(prev_threads);
    throw;
  }
  if (threads > 1) at::set_num_threads(prev_threads);
  DatasetInfo info;
  info.split = opt.split;
  info.seed = opt.seed;
  info.effective_seed = eff;
  nlohmann::json cfg = gen.config;
  cfg["poses"] = opt.poses;
  cfg["body"]["path"] = gen.body_name;
  info.config_json = cfg.dump();
  for (int i = 0; i < opt.outfits; ++i) {
    char id[16];
    std::snprintf(id, sizeof id, "%05d", i);
    info.outfit_ids.push_back(id);
  }
  write_dataset_info(opt.out, info);
}

}  // namespace pd
