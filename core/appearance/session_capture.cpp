// A capture folder from a fit session (see session_capture.h).
#include "core/appearance/session_capture.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include <nlohmann/json.hpp>

#include "core/fit/fit_session.h"
#include "core/fit/video_fit.h"
#include "core/fit/visibility.h"
#include "core/io/image_sequence.h"
#include "core/io/keypoints.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/job.h"
#include "core/util/json.h"
#include "core/util/log.h"

namespace fs = std::filesystem;

namespace pd {

namespace {

// `m` grown by `r` pixels (square neighbourhood, two separable passes).
Mask dilate(const Mask& m, int r) {
  if (r <= 0) return m;
  Mask a = m, b = m;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      uint8_t v = 0;
      for (int k = std::max(0, x - r); k <= std::min(m.width - 1, x + r) && !v; ++k) v = m.at(k, y);
      a.at(x, y) = v;
    }
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      uint8_t v = 0;
      for (int k = std::max(0, y - r); k <= std::min(m.height - 1, y + r) && !v; ++k) v = a.at(x, k);
      b.at(x, y) = v;
    }
  return b;
}

Mask united(const Mask& a, const Mask& b) {
  Mask u = a;
  for (size_t i = 0; i < u.data.size(); ++i) u.data[i] = a.data[i] | b.data[i];
  return u;
}

void write_frame(const std::string& out, const FittedFrame& f, const Body& body, SessionCaptureResult& result) {
  const ImageU8 rgb = apply_crop(f.image, f.crop);
  const Mask cloth = crop_mask(f.cloth, f.crop);
  Mask person;
  if (!f.person.empty()) {
    person = united(crop_mask(f.person, f.crop), cloth);
  } else {
    person = session_person_mask(rgb, cloth, body_silhouette(body, f.body, f.camera));
    ++result.derived_person_masks;
  }
  const std::string base = out + "/" + f.name;
  fs::create_directories(fs::path(base).parent_path());
  save_image(base + ".png", rgb);
  save_mask(base + "_cloth.png", cloth);
  save_mask(base + "_person.png", person);
  write_openpose(base + "_keypoints.json", {keypoints_in_crop(f.keypoints, f.crop)});
}

nlohmann::json fit_entry(const BodyParams& p, const Camera& c) {
  return {{"pose", std::vector<float>(p.pose.begin(), p.pose.end())},
          {"trans", std::vector<float>(p.trans.begin(), p.trans.end())},
          {"camera", camera_to_json(c)}};
}

}  // namespace

Mask body_silhouette(const Body& body, const BodyParams& params, const Camera& camera) {
  const DepthMap depth = rasterize_depth(body.pose(params).vertices, body.faces(), camera);
  Mask m;
  m.width = camera.width;
  m.height = camera.height;
  m.data.resize(size_t(m.width) * m.height);
  for (size_t i = 0; i < m.data.size(); ++i) m.data[i] = std::isfinite(depth.depth[i]) ? 1 : 0;
  return m;
}

Mask session_person_mask(const ImageU8& image, const Mask& cloth, const Mask& body_sil) {
  if (cloth.width != image.width || cloth.height != image.height || body_sil.width != image.width ||
      body_sil.height != image.height)
    throw_error("person mask", "the image, cloth mask and body silhouette must have one size");
  const int side = std::max(image.width, image.height);
  const Mask seed = united(cloth, body_sil);
  const Mask fallback = seed;
  if (seed.count() == 0) return fallback;
  GrabCutInput in;
  const Mask grown = dilate(seed, std::max(2, side / 80));
  in.init = &grown;
  in.iterations = 4;
  in.stroke_radius = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      if (cloth.at(x, y)) in.foreground_strokes.push_back({x, y});
  // Certain background: a sparse grid of pixels well away from the person.
  const Mask near = dilate(seed, std::max(4, side / 12));
  const int step = std::max(2, side / 64);
  for (int y = 0; y < image.height; y += step)
    for (int x = 0; x < image.width; x += step)
      if (!near.at(x, y)) in.background_strokes.push_back({x, y});
  Mask cut;
  try {
    cut = grabcut_mask(image, in);
  } catch (const Error& e) {
    log_warning("person mask: GrabCut failed (", e.what(), "); using the cloth mask and the body's silhouette");
    return fallback;
  }
  cut = united(cut, cloth);
  size_t kept = 0;
  for (size_t i = 0; i < cut.data.size(); ++i) kept += cut.data[i] && body_sil.data[i];
  if (2 * kept < body_sil.count()) return fallback;
  return cut;
}

SessionCaptureResult write_session_capture(const SessionCaptureOptions& o, JobContext* ctx) {
  if (o.session.empty()) throw_error("--session", "a fit session folder is required");
  if (o.out.empty()) throw_error("--out", "a capture folder to write is required");
  const FitSession s = load_session(o.session);
  const std::string where = o.session + "/session.json";
  if (s.code.empty()) throw_error(where, "has no outfit code (fit the outfit first: the capture draws on it)");
  Body body(s.body_path.empty() ? default_body_path() : s.body_path);
  std::map<int, std::string> person_files;
  if (!o.person_masks.empty()) person_files = numbered_images(o.person_masks);

  std::vector<FittedFrame> frames;
  SessionCaptureResult result;
  std::array<float, 10> betas = s.body.betas;
  if (s.video.is_null()) {
    // One photo: its inputs as the session names them (edited ones from the session folder).
    FitInputs given;
    if (s.mask_source.edited) {
      given.mask = s.edited_mask;
      given.mask_source = s.mask_source;
    }
    if (s.keypoints_source.edited) {
      given.keypoints = s.edited_keypoints;
      given.keypoints_source = s.keypoints_source;
    }
    FitInputs in = load_fit_inputs(s.inputs, given);
    if (in.mask.empty()) throw_error(where, "names no cloth mask");
    FittedFrame f;
    f.name = "train/0000";
    f.image = std::move(in.image);
    f.cloth = std::move(in.mask);
    f.person = std::move(in.person_mask);
    f.keypoints = in.keypoints;
    f.crop = s.crop;
    f.camera = s.camera;
    f.body = s.body;
    frames.push_back(std::move(f));
  } else {
    const VideoFit v = video_fit_from_json(s.video, o.session + "/video.json");
    betas = v.betas;
    std::vector<const VideoFrameFit*> fitted;
    for (const auto& f : v.frames)
      if (f.fitted) fitted.push_back(&f);
    if (o.max_frames > 0 && int(fitted.size()) > o.max_frames) {
      std::vector<const VideoFrameFit*> pick;
      for (int k = 0; k < o.max_frames; ++k) pick.push_back(fitted[size_t(k) * fitted.size() / size_t(o.max_frames)]);
      fitted = pick;
    }
    std::map<int, std::string> mask_files;
    if (!v.masks.empty() && fs::is_directory(v.masks)) mask_files = numbered_images(v.masks);
    FrameSequence seq(v.video);
    MaskOptions mo = s.inputs.mask_options;
    mo.allow_empty = true;
    for (const VideoFrameFit* f : fitted) {
      const auto mf = mask_files.find(f->number);
      if (mf == mask_files.end()) {
        result.skipped.push_back(f->name + ": its cloth mask was propagated during the fit and not kept");
        continue;
      }
      FittedFrame sf;
      char name[32];
      std::snprintf(name, sizeof name, "train/%04zu", frames.size());
      sf.name = name;
      sf.number = f->number;
      sf.image = seq.read(f->position);
      sf.cloth = load_cloth_mask(mf->second, mo, sf.image.width, sf.image.height);
      const auto pf = person_files.find(f->number);
      if (pf != person_files.end()) {
        MaskOptions po;
        po.format = MaskFormat::Binary;
        sf.person = load_cloth_mask(pf->second, po, sf.image.width, sf.image.height);
      }
      sf.keypoints = f->keypoints;
      sf.crop = f->crop;
      sf.camera = f->camera;
      sf.body = f->body;
      frames.push_back(std::move(sf));
      if (ctx) {
        ctx->report(long(frames.size()), long(fitted.size()), 0.0, "reading " + f->name);
        ctx->check_cancelled();
      }
    }
  }
  for (const auto& why : result.skipped) log_info("session capture: skipped ", why);
  if (frames.empty()) throw_error(where, "no frame of the session can be captured (the messages say why)");

  fs::create_directories(o.out);
  fs::remove(o.out + "/capture.json");  // a capture is whole once capture.json is written (last)
  nlohmann::json fits = {{"version", 1},
                         {"comment", "The fitted bodies of a session (pointdrape capture-appearance --session): "
                                     "truth.json's format, the fits instead of the truth."},
                         {"betas", std::vector<float>(betas.begin(), betas.end())},
                         {"frames", nlohmann::json::object()}};
  nlohmann::json list = nlohmann::json::array();
  for (size_t i = 0; i < frames.size(); ++i) {
    const FittedFrame& f = frames[i];
    write_frame(o.out, f, body, result);
    fits["frames"][f.name] = fit_entry(f.body, f.camera);
    list.push_back({{"name", f.name}, {"split", f.split}, {"frame_number", f.number}});
    ++result.frames;
    if (ctx) {
      ctx->report(long(i + 1), long(frames.size()), 0.0, "writing " + f.name);
      ctx->check_cancelled();
    }
  }
  write_file_atomic(o.out + "/fitted.json", fits.dump(1) + "\n");
  nlohmann::json info = {{"version", 1},
                         {"kind", "pointdrape-capture"},
                         {"width", frames[0].crop.size},
                         {"height", frames[0].crop.size},
                         {"body_model", fs::path(body.path()).filename().string()},
                         {"generator", "session"},
                         {"session", fs::absolute(o.session).lexically_normal().string()},
                         {"code", s.code},
                         {"code_mask_iou", s.mask_iou},
                         {"frames", list}};
  write_file_atomic(o.out + "/capture.json", info.dump(1) + "\n");
  log_info("session capture: ", result.frames, " frames (", result.derived_person_masks,
           " person masks from GrabCut) to ", o.out);
  return result;
}

void append_fitted_frames(const std::string& out, const std::vector<FittedFrame>& frames, const Body& body,
                          SessionCaptureResult* result) {
  const std::string info_path = out + "/capture.json", fits_path = out + "/fitted.json";
  nlohmann::json info = parse_json(read_file(info_path), info_path);
  nlohmann::json fits = parse_json(read_file(fits_path), fits_path);
  if (info.value("generator", std::string()) != "session" || !info.contains("frames") || !fits.contains("frames"))
    throw_error(info_path, "is not a capture made from a fit session (generator \"session\", with fitted.json)");
  const int size = info.value("width", 0);
  SessionCaptureResult local;
  SessionCaptureResult& r = result ? *result : local;
  for (const FittedFrame& f : frames) {
    if (fits["frames"].contains(f.name)) throw_error(info_path, "already has a frame " + f.name);
    if (f.crop.size != size)
      throw_error(f.name, "crop of " + std::to_string(f.crop.size) + " px, the capture's frames are " +
                              std::to_string(size) + " px");
    write_frame(out, f, body, r);
    fits["frames"][f.name] = fit_entry(f.body, f.camera);
    info["frames"].push_back({{"name", f.name}, {"split", f.split}, {"frame_number", f.number}});
    ++r.frames;
  }
  write_file_atomic(fits_path, fits.dump(1) + "\n");
  write_file_atomic(info_path, info.dump(1) + "\n");
}

}  // namespace pd
