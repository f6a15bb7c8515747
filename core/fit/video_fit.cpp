// Body tracking through a video and one outfit code for it (see video_fit.h).
#include "core/fit/video_fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>

#include <torch/torch.h>

#include "core/fit/fit_overlay.h"
#include "core/fit/outfit_drape.h"
#include "core/fit/visibility.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/json.h"
#include "core/util/log.h"

namespace fs = std::filesystem;

namespace pd {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string absolute(const std::string& p) { return p.empty() ? p : fs::absolute(p).lexically_normal().string(); }

// Box IoU of two {x0, y0, x1, y1} boxes.
double box_iou(const std::array<float, 4>& a, const std::array<float, 4>& b) {
  const double ix = std::max(0.0, double(std::min(a[2], b[2]) - std::max(a[0], b[0])));
  const double iy = std::max(0.0, double(std::min(a[3], b[3]) - std::max(a[1], b[1])));
  const double inter = ix * iy;
  const double ua = double(a[2] - a[0]) * (a[3] - a[1]) + double(b[2] - b[0]) * (b[3] - b[1]) - inter;
  return ua > 0 ? inter / ua : 0.0;
}

// The person of a frame: the first frame's by index (or the largest), a later frame's the one
// whose keypoint box overlaps the previous frame's person most.
PersonKeypoints pick_person(const std::vector<PersonKeypoints>& people, const PersonKeypoints* previous, int index,
                            const std::string& where) {
  if (people.empty()) throw_error(where, "nobody detected");
  if (!previous) {
    if (index >= 0) {
      if (index >= int(people.size()))
        throw_error(where, "person " + std::to_string(index) + " requested, the file has " + std::to_string(people.size()));
      return people[size_t(index)];
    }
    size_t best = 0;
    double best_area = -1;
    for (size_t i = 0; i < people.size(); ++i) {
      const auto b = people[i].bbox(0.1f);
      const double area = double(b[2] - b[0]) * (b[3] - b[1]);
      if (area > best_area) {
        best_area = area;
        best = i;
      }
    }
    return people[best];
  }
  const auto pb = previous->bbox(0.1f);
  size_t best = 0;
  double best_iou = -1;
  for (size_t i = 0; i < people.size(); ++i) {
    const double iou = box_iou(people[i].bbox(0.1f), pb);
    if (iou > best_iou) {
      best_iou = iou;
      best = i;
    }
  }
  return people[best];
}

std::array<int, 4> mask_box(const Mask& m) {
  int x0 = m.width, y0 = m.height, x1 = -1, y1 = -1;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x)
      if (m.at(x, y)) {
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
      }
  return {x0, y0, x1, y1};
}

// One frame as the tracker sees it.
struct Work {
  int frame = 0;             // index into VideoFit::frames
  int position = 0;
  PersonKeypoints kp;        // original px
  std::string mask_path;
  Mask mask;                 // original px (empty until loaded or propagated)
  bool propagated = false;
  CropTransform crop;
  PersonKeypoints kp_crop;
  BodyFitResult pass1, pass2;
  bool reacquired = false;
  double seconds = 0;
};

void check_positive(const char* key, double v, const std::string& path) {
  if (!std::isfinite(v) || v < 0) throw_error(path + ": key '" + key + "'", "expected a finite number >= 0, got " + std::to_string(v));
}

}  // namespace

// The mask of the frame `to` propagated from the neighbouring frame's `from` mask: shifted by
// the person's keypoint-box motion, then GrabCut on the new frame seeded by it, in a square
// region around it (the rest of the frame stays background).
Mask propagate_cloth_mask(const Mask& from, const PersonKeypoints& kp_from, const PersonKeypoints& kp_to, const ImageU8& image) {
  const auto b0 = kp_from.bbox(0.1f), b1 = kp_to.bbox(0.1f);
  const int sx = int(std::lround(0.5 * ((b1[0] + b1[2]) - (b0[0] + b0[2]))));
  const int sy = int(std::lround(0.5 * ((b1[1] + b1[3]) - (b0[1] + b0[3]))));
  Mask shifted;
  shifted.width = from.width;
  shifted.height = from.height;
  shifted.data.assign(from.data.size(), 0);
  for (int y = 0; y < from.height; ++y)
    for (int x = 0; x < from.width; ++x) {
      const int xs = x - sx, ys = y - sy;
      if (xs >= 0 && ys >= 0 && xs < from.width && ys < from.height && from.at(xs, ys)) shifted.at(x, y) = 1;
    }
  const auto box = mask_box(shifted);
  if (box[2] < 0) return shifted;
  // The region: the mask's box grown by 25% on each side, clipped to the frame.
  const int gx = (box[2] - box[0] + 1) / 4 + 4, gy = (box[3] - box[1] + 1) / 4 + 4;
  const int x0 = std::max(0, box[0] - gx), y0 = std::max(0, box[1] - gy);
  const int x1 = std::min(image.width - 1, box[2] + gx), y1 = std::min(image.height - 1, box[3] + gy);
  const int w = x1 - x0 + 1, h = y1 - y0 + 1;
  ImageU8 sub;
  sub.width = w;
  sub.height = h;
  sub.channels = 3;
  sub.data.resize(size_t(w) * h * 3);
  Mask init;
  init.width = w;
  init.height = h;
  init.data.resize(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) sub.at(x, y, c) = image.at(x0 + x, y0 + y, c);
      init.at(x, y) = shifted.at(x0 + x, y0 + y);
    }
  GrabCutInput in;
  in.init = &init;
  in.iterations = 3;
  Mask cut = grabcut_mask(sub, in);
  Mask out;
  out.width = from.width;
  out.height = from.height;
  out.data.assign(from.data.size(), 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) out.at(x0 + x, y0 + y) = cut.at(x, y);
  // GrabCut can lose the garment on a frame that hardly shows it: keep the shifted mask then.
  if (out.count() < shifted.count() / 4) return shifted;
  return out;
}

VideoFitOptions load_video_fit_options(const std::string& path_in) {
  const std::string path = path_in.empty() ? asset_path("configs/fit_video.json") : path_in;
  VideoFitOptions o;
  if (path_in.empty() && !fs::exists(path)) return o;
  nlohmann::json j = parse_json(read_file(path), path);
  check_config_version(j, path);
  read_opt(j, "min_frames", o.min_frames, path);
  read_opt(j, "temporal_weight", o.temporal_weight, path);
  read_opt(j, "track_stage_iterations", o.track_stage_iterations, path);
  read_opt(j, "reacquire_px", o.reacquire_px, path);
  read_opt(j, "code_frames", o.code_frames, path);
  read_opt(j, "code_seed_views", o.code_seed_views, path);
  read_opt(j, "code_joint_iterations", o.code_joint_iterations, path);
  read_opt(j, "max_propagation_gap", o.max_propagation_gap, path);
  if (o.min_frames < 1) throw_error(path + ": key 'min_frames'", "expected at least 1");
  check_positive("temporal_weight", o.temporal_weight, path);
  check_positive("reacquire_px", o.reacquire_px, path);
  for (int it : o.track_stage_iterations)
    if (it < 0 || it > 1000) throw_error(path + ": key 'track_stage_iterations'", "expected 4 counts in 0..1000");
  if (o.code_frames < 1 || o.code_seed_views < 1 || o.code_joint_iterations < 0)
    throw_error(path + ": key 'code_frames'", "expected code_frames >= 1, code_seed_views >= 1, code_joint_iterations >= 0");
  if (o.max_propagation_gap < 1) throw_error(path + ": key 'max_propagation_gap'", "expected at least 1");
  return o;
}

int VideoFit::fitted_count() const {
  return int(std::count_if(frames.begin(), frames.end(), [](const VideoFrameFit& f) { return f.fitted; }));
}

std::array<double, 3> camera_t_for_crop(const std::array<double, 3>& t, const CropTransform& a, const CropTransform& b,
                                        const Camera& cam) {
  // Weak perspective at the body's depth t_z: u_orig = (f / s) (x + t_x) / t_z + (c - d) / s.
  // Same scale in the new crop: t_z' = t_z s_a / s_b; same offset: t_x' = t_x + ((c - d_a) / s_a - (c - d_b) / s_b) / k.
  const double tz = std::max(1e-3, t[2]);
  const double tz2 = tz * a.scale / b.scale;
  const double kx = cam.fx / (a.scale * tz), ky = cam.fy / (a.scale * tz);
  const double tx = t[0] + ((cam.cx - a.dx) / a.scale - (cam.cx - b.dx) / b.scale) / kx;
  const double ty = t[1] + ((cam.cy - a.dy) / a.scale - (cam.cy - b.dy) / b.scale) / ky;
  return {tx, ty, tz2};
}

nlohmann::json video_fit_to_json(const VideoFit& v) {
  nlohmann::json j;
  j["format"] = "pointdrape-video-fit";
  j["version"] = 1;
  j["video"] = v.video;
  j["masks"] = v.masks;
  j["keypoints"] = v.keypoints;
  j["image_size"] = {v.image_width, v.image_height};
  j["crop_size"] = v.crop_size;
  j["betas"] = v.betas;
  j["code"] = v.code;
  j["code_frames"] = v.code_frames;
  j["code_mask_iou"] = v.code_mask_iou;
  j["reference"] = v.reference;
  j["seconds"] = {{"body", v.seconds_body}, {"outfit", v.seconds_outfit}, {"total", v.seconds}};
  nlohmann::json frames = nlohmann::json::array();
  for (const auto& f : v.frames) {
    nlohmann::json fj = {{"position", f.position}, {"number", f.number}, {"name", f.name}, {"fitted", f.fitted}};
    if (!f.fitted) {
      fj["skipped"] = f.skipped;
    } else {
      fj["mask_propagated"] = f.mask_propagated;
      fj["reacquired"] = f.reacquired;
      fj["crop"] = {{"scale", f.crop.scale}, {"dx", f.crop.dx}, {"dy", f.crop.dy}, {"size", f.crop.size}};
      fj["camera"] = camera_to_json(f.camera);
      fj["camera_original"] = camera_to_json(f.camera_original);
      fj["pose"] = f.body.pose;
      fj["keypoints"] = nlohmann::json::parse(openpose_json({f.keypoints}));
      fj["reproj_px"] = f.reproj_px;
      fj["reproj_px_crop"] = f.reproj_px_crop;
      fj["seconds"] = f.seconds;
    }
    frames.push_back(std::move(fj));
  }
  j["frames"] = std::move(frames);
  return j;
}

VideoFit video_fit_from_json(const nlohmann::json& j, const std::string& where) {
  VideoFit v;
  std::string field = "format";
  try {
    if (j.at("format").get<std::string>() != "pointdrape-video-fit") throw_error(where, "not a video fit (format)");
    field = "version";
    if (j.at("version").get<int>() != 1) throw_error(where + ": version", "expected 1, got " + j.at("version").dump());
    field = "video";
    v.video = j.at("video").get<std::string>();
    v.masks = j.value("masks", std::string());
    v.keypoints = j.value("keypoints", std::string());
    field = "image_size";
    v.image_width = j.at("image_size").at(0).get<int>();
    v.image_height = j.at("image_size").at(1).get<int>();
    field = "crop_size";
    v.crop_size = j.at("crop_size").get<int>();
    field = "betas";
    v.betas = j.at("betas").get<std::array<float, 10>>();
    field = "code";
    v.code = j.at("code").get<std::vector<float>>();
    field = "code_frames";
    v.code_frames = j.at("code_frames").get<std::vector<int>>();
    v.code_mask_iou = j.value("code_mask_iou", 0.0);
    field = "reference";
    v.reference = j.at("reference").get<int>();
    field = "seconds";
    if (j.contains("seconds")) {
      v.seconds_body = j["seconds"].value("body", 0.0);
      v.seconds_outfit = j["seconds"].value("outfit", 0.0);
      v.seconds = j["seconds"].value("total", 0.0);
    }
    const auto& frames = j.at("frames");
    for (size_t i = 0; i < frames.size(); ++i) {
      field = "frames[" + std::to_string(i) + "]";
      const auto& fj = frames.at(i);
      VideoFrameFit f;
      f.position = fj.at("position").get<int>();
      f.number = fj.at("number").get<int>();
      f.name = fj.at("name").get<std::string>();
      f.fitted = fj.at("fitted").get<bool>();
      if (!f.fitted) {
        f.skipped = fj.value("skipped", std::string());
      } else {
        f.mask_propagated = fj.value("mask_propagated", false);
        f.reacquired = fj.value("reacquired", false);
        const auto& c = fj.at("crop");
        f.crop.scale = c.at("scale").get<double>();
        f.crop.dx = c.at("dx").get<double>();
        f.crop.dy = c.at("dy").get<double>();
        f.crop.size = c.at("size").get<int>();
        f.camera = camera_from_json(fj.at("camera"), where + ": " + field + ".camera");
        f.camera_original = camera_from_json(fj.at("camera_original"), where + ": " + field + ".camera_original");
        f.body.pose = fj.at("pose").get<std::array<float, 72>>();
        f.body.betas = v.betas;
        const auto people = parse_openpose_json(fj.at("keypoints").dump(), where + ": " + field + ".keypoints");
        if (people.size() != 1) throw_error(where + ": " + field + ".keypoints", "expected one person");
        f.keypoints = people[0];
        f.reproj_px = fj.value("reproj_px", 0.0);
        f.reproj_px_crop = fj.value("reproj_px_crop", 0.0);
        f.seconds = fj.value("seconds", 0.0);
        for (float p : f.body.pose)
          if (!std::isfinite(p)) throw_error(where + ": " + field + ".pose", "expected finite angles");
        if (!(f.crop.scale > 0) || !std::isfinite(f.crop.dx) || !std::isfinite(f.crop.dy))
          throw_error(where + ": " + field + ".crop", "expected a finite scale > 0");
      }
      v.frames.push_back(std::move(f));
    }
  } catch (const nlohmann::json::exception& e) {
    throw_error(where + ": " + field, std::string("missing or wrong type: ") + e.what());
  }
  for (float b : v.betas)
    if (!std::isfinite(b) || std::abs(b) > 10) throw_error(where + ": betas", "expected finite values within +-10");
  for (float c : v.code)
    if (!std::isfinite(c)) throw_error(where + ": code", "expected finite values");
  const int n = int(v.frames.size());
  if (v.reference < -1 || v.reference >= n) throw_error(where + ": reference", "expected a frame index below " + std::to_string(n));
  for (int c : v.code_frames)
    if (c < 0 || c >= n) throw_error(where + ": code_frames", "expected frame indices below " + std::to_string(n));
  return v;
}

namespace {

// The job's progress: `done` of `total` steps.
struct Progress {
  JobContext* ctx = nullptr;
  long done = 0, total = 0;
  void operator()(double loss, const std::string& what) const {
    if (ctx) {
      ctx->report(done, total, loss, what);
      ctx->check_cancelled();
    }
  }
};

void skip(VideoFit& v, const Work& w, const std::string& why) {
  VideoFrameFit& f = v.frames[size_t(w.frame)];
  f.skipped = why;
  log_info("fit-video: ", f.name, " skipped: ", why);
}

// Every selected frame into v.frames; the ones with keypoints (and a mask file, unless masks are
// propagated) and a person in them into the work list.
std::vector<Work> select_frames(const VideoFitRequest& req, const FrameSequence& seq, const std::vector<int>& positions,
                                const std::map<int, std::string>& kp_files,
                                const std::map<int, std::string>& mask_files, VideoFit& v) {
  std::vector<Work> work;
  const PersonKeypoints* previous = nullptr;
  for (int position : positions) {
    VideoFrameFit f;
    f.position = position;
    f.number = seq.number(position);
    f.name = seq.name(position);
    const auto kp_it = kp_files.find(f.number);
    const auto mask_it = mask_files.find(f.number);
    if (kp_it == kp_files.end()) {
      f.skipped = "no keypoint file for frame number " + std::to_string(f.number);
    } else if (req.fit_outfit && mask_it == mask_files.end() && !req.propagate_masks) {
      f.skipped = "no cloth mask for frame number " + std::to_string(f.number) + " (--propagate-masks fills such frames)";
    } else {
      try {
        Work w;
        w.frame = int(v.frames.size());
        w.position = position;
        w.kp = pick_person(read_openpose_people(kp_it->second), previous, req.person, kp_it->second);
        if (mask_it != mask_files.end()) w.mask_path = mask_it->second;
        work.push_back(std::move(w));
        previous = &work.back().kp;
      } catch (const Error& e) {
        f.skipped = e.what();
      }
    }
    if (!f.skipped.empty()) log_info("fit-video: ", f.name, " skipped: ", f.skipped);
    v.frames.push_back(std::move(f));
  }
  return work;
}

// Loads the mask files; runs of frames without one get the mask before them (first half) or
// after them (second half) propagated; frames a mask cannot reach are dropped.
void load_masks(std::vector<Work>& work, const VideoFitRequest& req, FrameSequence& seq,
                const VideoFitOptions& vo, VideoFit& v, const Progress& report) {
  for (auto& w : work)
    if (!w.mask_path.empty()) {
      MaskOptions mo = req.mask_options;
      mo.allow_empty = true;
      w.mask = load_cloth_mask(w.mask_path, mo, v.image_width, v.image_height);
    }
  if (std::none_of(work.begin(), work.end(), [](const Work& w) { return !w.mask.data.empty(); }))
    throw_error(req.masks, "no cloth mask matches a usable frame (mask files are matched by the frame number in their name)");
  const int n = int(work.size());
  std::vector<int> has(static_cast<size_t>(n), 0);
  for (int i = 0; i < n; ++i) has[size_t(i)] = !work[size_t(i)].mask.data.empty();
  auto propagate = [&](int from, int to) {
    const Work& src = work[size_t(from)];
    Work& dst = work[size_t(to)];
    if (std::abs(seq.number(dst.position) - seq.number(src.position)) > vo.max_propagation_gap || src.mask.data.empty())
      return;
    report(0.0, "propagating the mask to " + seq.name(dst.position));
    dst.mask = propagate_cloth_mask(src.mask, src.kp, dst.kp, seq.read(dst.position));
    dst.propagated = true;
  };
  int i = 0;
  while (i < n) {
    if (has[size_t(i)]) {
      ++i;
      continue;
    }
    int j = i;
    while (j < n && !has[size_t(j)]) ++j;  // [i, j) without masks
    const int before = i - 1, after = j < n ? j : -1;
    const int mid = before < 0 ? i : after < 0 ? j : (i + j) / 2;
    for (int k = i; k < mid; ++k) propagate(k - 1, k);
    for (int k = j - 1; k >= mid; --k)
      if (after >= 0) propagate(k + 1, k);
    i = j;
  }
  std::vector<Work> kept;
  for (auto& w : work) {
    if (w.mask.data.empty() || w.mask.count() == 0) {
      skip(v, w, w.mask.data.empty() ? "no mask within " + std::to_string(vo.max_propagation_gap) + " frames to propagate from"
                                     : "the cloth mask is empty");
      continue;
    }
    kept.push_back(std::move(w));
  }
  work = std::move(kept);
}

// Each frame's crop and its keypoints in it; frames whose keypoints leave the image are dropped.
void crop_frames(std::vector<Work>& work, VideoFit& v, int size, double margin) {
  std::vector<Work> kept;
  for (auto& w : work) {
    try {
      check_keypoints_in_image(w.kp, v.frames[size_t(w.frame)].name, v.image_width, v.image_height);
    } catch (const Error& e) {
      skip(v, w, e.what());
      continue;
    }
    w.crop = working_crop(&w.kp, w.mask.data.empty() ? nullptr : &w.mask, size, margin);
    w.kp_crop = keypoints_in_crop(w.kp, w.crop);
    kept.push_back(std::move(w));
  }
  work = std::move(kept);
}

// One tracking pass: each frame from the previous one's fit (the first from scratch in pass 1,
// from its pass-1 fit in pass 2), a lost frame re-acquired; `shape` held when given.
void track_pass(std::vector<Work>& work, int pass, const std::array<float, 10>* shape, const Body& body,
                const BodyFitOptions& bopt, const VideoFitOptions& vo, int S, const FrameSequence& seq,
                Snapshot<BodyFitState>* body_snap, Progress& report) {
  BodyFitOptions track = bopt;
  track.stage_iterations = vo.track_stage_iterations;
  for (size_t i = 0; i < work.size(); ++i) {
    Work& w = work[i];
    const auto tf = Clock::now();
    BodyFitResult& out = pass == 1 ? w.pass1 : w.pass2;
    const BodyFitResult* prev = i == 0 ? nullptr : (pass == 1 ? &work[i - 1].pass1 : &work[i - 1].pass2);
    BodyFitStart start;
    bool have_start = false;
    if (prev) {
      start.params = prev->params;
      start.cam_t = camera_t_for_crop(prev->camera.t, work[i - 1].crop, w.crop, prev->camera);
      start.temporal_weight = vo.temporal_weight;
      have_start = true;
    } else if (pass == 2) {
      start.params = w.pass1.params;  // the first frame: its own pass-1 fit, the shape set
      start.cam_t = w.pass1.camera.t;
      have_start = true;
    }
    if (shape) {
      start.params.betas = *shape;
      start.fix_shape = true;
    }
    if (have_start) {
      out = fit_body(body, w.kp_crop, S, S, track, nullptr, body_snap, nullptr, &start);
      if (out.reproj_px > vo.reacquire_px) {
        // Lost: fit the frame from scratch too and keep the better.
        BodyFitResult fresh = fit_body(body, w.kp_crop, S, S, bopt, nullptr, body_snap);
        if (shape) {
          BodyFitStart again;
          again.params = fresh.params;
          again.params.betas = *shape;
          again.cam_t = fresh.camera.t;
          again.fix_shape = true;
          fresh = fit_body(body, w.kp_crop, S, S, track, nullptr, body_snap, nullptr, &again);
        }
        if (fresh.reproj_px < out.reproj_px) {
          out = fresh;
          w.reacquired = true;
        }
      }
    } else {
      out = fit_body(body, w.kp_crop, S, S, bopt, nullptr, body_snap);
    }
    w.seconds += seconds_since(tf);
    ++report.done;
    report(out.reproj_px, "pass " + std::to_string(pass) + "/2: " + seq.name(w.position));
  }
}

// The per-coefficient median of the pass-1 shapes.
std::array<float, 10> median_shape(const std::vector<Work>& work) {
  std::array<float, 10> betas{};
  for (size_t b = 0; b < betas.size(); ++b) {
    std::vector<float> vals;
    for (const auto& w : work) vals.push_back(w.pass1.params.betas[b]);
    std::nth_element(vals.begin(), vals.begin() + vals.size() / 2, vals.end());
    betas[b] = vals[vals.size() / 2];
  }
  return betas;
}

// The pass-2 fits into v.frames.
void store_frames(const std::vector<Work>& work, VideoFit& v) {
  for (const Work& w : work) {
    VideoFrameFit& f = v.frames[size_t(w.frame)];
    f.fitted = true;
    f.mask_propagated = w.propagated;
    f.reacquired = w.reacquired;
    f.crop = w.crop;
    f.camera = w.pass2.camera;
    f.camera_original = f.camera.transformed(1.0 / w.crop.scale, -w.crop.dx / w.crop.scale, -w.crop.dy / w.crop.scale,
                                             v.image_width, v.image_height);
    f.body = w.pass2.params;
    f.body.betas = v.betas;
    f.keypoints = w.kp;
    f.reproj_px_crop = w.pass2.reproj_px;
    f.reproj_px = w.pass2.reproj_px / w.crop.scale;
    f.seconds = w.seconds;
  }
}

// The frames the code is fitted on: `count` spread evenly over the work list.
std::vector<size_t> spread_frames(size_t n, int count) {
  std::vector<size_t> out;
  const int nc = std::min<int>(count, int(n));
  for (int k = 0; k < nc; ++k) out.push_back(size_t((2 * k + 1) * n / (2 * size_t(nc))));
  return out;
}

// The outfit code fitted jointly on the code frames (v.code, v.code_frames, v.code_mask_iou);
// returns the fit's loss.
double fit_code(const std::vector<Work>& work, const std::vector<size_t>& code_work, const OutfitModel& model,
              const Body& body, const OutfitFitOptions& oopt, const VideoFitOptions& vo, int S,
              const std::string& masks_dir, VideoFit& v, JobContext* ctx) {
  const int So = oopt.image_size;
  std::vector<OutfitView> views;
  for (size_t k : code_work) {
    const Work& w = work[k];
    const BodyParams& params = v.frames[size_t(w.frame)].body;
    OutfitView view;
    view.drape = make_drape_function(model, body, params);
    view.camera = w.pass2.camera.transformed(double(So) / S, 0, 0, So, So);
    view.mask = crop_mask(w.mask, scaled_crop(w.crop, So));
    if (view.mask.count() == 0) continue;
    view.depth = rasterize_depth(body.pose(params).vertices, body.faces(), view.camera);
    views.push_back(std::move(view));
    v.code_frames.push_back(w.frame);
  }
  if (views.empty()) throw_error(masks_dir, "no code frame's cloth mask covers anything inside the person crop");
  const OutfitFitResult r = fit_outfit_code_views(views, model.code_dim, oopt,
                                                  std::min<int>(vo.code_seed_views, int(views.size())),
                                                  vo.code_joint_iterations, ctx);
  for (float c : r.code)
    if (!std::isfinite(c)) throw_error("fit-video", "the outfit fit's code is not finite (NaN/inf)");
  v.code = r.code;
  v.code_mask_iou = r.mask_iou;
  return r.loss;
}

}  // namespace

FitSession run_video_fit(const VideoFitRequest& req, JobContext* ctx, Snapshot<BodyFitState>* body_snap,
                         Snapshot<OutfitFitState>* outfit_snap) {
  (void)outfit_snap;
  const auto t0 = Clock::now();
  const VideoFitOptions vo = load_video_fit_options(req.video_config);
  const BodyFitOptions bopt = load_body_fit_options(req.body_config);
  if (req.keypoints.empty()) throw_error("fit-video", "--keypoints: a folder of OpenPose keypoint files is required");
  if (req.fit_outfit && req.masks.empty()) throw_error("fit-video", "--masks: a folder of cloth masks is required to fit the outfit");
  FrameSequence seq(req.video);
  const std::vector<int> positions = seq.select(req.range, "--frames");
  const auto kp_files = openpose_folder(req.keypoints, req.keypoints_name);
  std::map<int, std::string> mask_files;
  if (!req.masks.empty()) mask_files = numbered_images(req.masks);
  const int S = bopt.crop_size;

  VideoFit v;
  v.video = absolute(req.video);
  v.masks = absolute(req.masks);
  v.keypoints = absolute(req.keypoints);
  v.crop_size = S;
  std::vector<Work> work = select_frames(req, seq, positions, kp_files, mask_files, v);
  if (int(work.size()) < vo.min_frames)
    throw_error(req.video, "only " + std::to_string(work.size()) + " of " + std::to_string(positions.size()) +
                               " frames have keypoints" + (req.fit_outfit ? " and a cloth mask" : std::string()) +
                               ", expected at least " + std::to_string(vo.min_frames) + " (the frames' messages say why)");
  {
    const ImageU8 first = seq.read(work.front().position);
    v.image_width = first.width;
    v.image_height = first.height;
  }
  Progress report{ctx, 0, long(work.size()) * 2 + (req.fit_outfit ? long(vo.code_frames) : 0)};
  if (req.fit_outfit) load_masks(work, req, seq, vo, v, report);
  crop_frames(work, v, S, bopt.crop_margin);
  if (int(work.size()) < vo.min_frames)
    throw_error(req.video, "only " + std::to_string(work.size()) + " frames are left to fit, expected at least " +
                               std::to_string(vo.min_frames) + " (the frames' messages say why)");

  // ---- The two tracking passes: the shape free, then the median shape held.
  const std::string body_path = req.body_path.empty() ? default_body_path() : absolute(req.body_path);
  Body body(body_path);
  const auto tb = Clock::now();
  track_pass(work, 1, nullptr, body, bopt, vo, S, seq, body_snap, report);
  v.betas = median_shape(work);
  track_pass(work, 2, &v.betas, body, bopt, vo, S, seq, body_snap, report);
  v.seconds_body = seconds_since(tb);
  store_frames(work, v);
  log_info("fit-video: ", work.size(), " frames tracked in ", v.seconds_body, " s (",
           v.seconds_body / double(work.size()), " s per frame)");

  // ---- The outfit code on several frames jointly; the session's frame: the code frame with a
  // mask file (not propagated) and the lowest error.
  const std::vector<size_t> code_work = spread_frames(work.size(), vo.code_frames);
  size_t ref = code_work.front();
  for (size_t k : code_work)
    if ((work[k].propagated < work[ref].propagated) ||
        (work[k].propagated == work[ref].propagated && work[k].pass2.reproj_px < work[ref].pass2.reproj_px))
      ref = k;
  v.reference = work[ref].frame;
  OutfitModel model;
  OutfitFitOptions oopt = load_outfit_fit_options(req.outfit_config);
  const int So = oopt.image_size;
  if (req.fit_outfit) {
    const auto to = Clock::now();
    model = load_outfit_model(req.model_path, body_path);
    oopt.start_candidates = model.codes;
    oopt.start_pool = std::max(oopt.start_pool, oopt.starts);
    report(0.0, "outfit code on " + std::to_string(code_work.size()) + " frames");
    const double loss = fit_code(work, code_work, model, body, oopt, vo, S, req.masks, v, ctx);
    v.seconds_outfit = seconds_since(to);
    report.done = report.total;
    report(loss, "outfit code fitted");
    log_info("fit-video: outfit code on ", v.code_frames.size(), " frames, mean mask IoU ", v.code_mask_iou, ", ",
             v.seconds_outfit, " s");
  }

  // ---- The session of the reference frame.
  FitSession s;
  s.model_source = model.source;
  const Work& rw = work[ref];
  const VideoFrameFit& rf = v.frames[size_t(v.reference)];
  s.inputs.image = seq.is_video() ? v.video : absolute((fs::path(req.video) / rf.name).string());
  s.inputs.frame = seq.is_video() ? rw.position : 0;
  s.inputs.mask = rw.propagated ? "" : absolute(rw.mask_path);
  s.inputs.mask_options = req.mask_options;
  s.inputs.keypoints = absolute(kp_files.at(rf.number));
  s.inputs.person = -1;
  s.inputs.crop_size = S;
  s.inputs.crop_margin = bopt.crop_margin;
  s.inputs.fit_outfit = req.fit_outfit;
  s.inputs.body_path = req.body_path;
  s.inputs.model_path = req.model_path;
  s.image_source.path = s.inputs.image;
  s.keypoints_source.path = s.inputs.keypoints;
  if (rw.propagated) {
    s.mask_source.edited = true;  // propagated in this run: saved into the session folder
    s.edited_mask = rw.mask;
  } else if (!rw.mask_path.empty()) {
    s.mask_source.path = s.inputs.mask;
  }
  s.image_width = v.image_width;
  s.image_height = v.image_height;
  s.crop = rw.crop;
  s.camera = rf.camera;
  s.camera_original = rf.camera_original;
  s.keypoints_crop = rw.kp_crop;
  s.body = rf.body;
  s.body_path = body_path;
  s.reproj_px = rf.reproj_px;
  s.reproj_px_crop = rf.reproj_px_crop;
  s.seconds_body = v.seconds_body;
  s.outfit_image_size = So;
  if (req.fit_outfit) {
    s.code = v.code;
    s.points = drape_outfit(model, body, s.body, s.code);
    const Camera cam_o = s.camera.transformed(double(So) / S, 0, 0, So, So);
    const PosedBody posed = body.pose(s.body);
    s.visible = visible_points(s.points, rasterize_depth(posed.vertices, body.faces(), cam_o), cam_o,
                               oopt.visibility_tolerance);
    s.mask_iou = mask_iou(splat_points_mask(s.points, s.visible, cam_o, oopt.splat_radius_px * So / 256.0),
                          crop_mask(rw.mask, scaled_crop(rw.crop, So)));
    s.seconds_outfit = v.seconds_outfit;
  }
  {
    const ImageU8 image = seq.read(rw.position);
    const ImageU8 crop_image = apply_crop(image, s.crop);
    s.overlay = render_fit_overlay(body, s.body, s.camera, s.points, &crop_image);
  }
  v.seconds = seconds_since(t0);
  s.seconds = v.seconds;
  s.video = video_fit_to_json(v);
  return s;
}

}  // namespace pd
