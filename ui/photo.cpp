// Photo inputs logic (no ImGui): the photo shown at once as the image-view backdrop, the
// cloth mask (import in every core/io/mask.h format, GrabCut job from a box, brush strokes,
// undo, atomic save) and the OpenPose keypoints (import, drag, confidence 0 / re-place, undo,
// atomic save). What is shown goes through s.session's image/mask/keypoint fields.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/io/image.h"
#include "core/io/keypoints.h"
#include "core/io/mask.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "ui/app_state.h"
#include "ui/panels.h"

namespace pd::ui {
namespace {

// The working camera of a photo before any fit: a front view (pi about X) at 5000 px per
// 512 px of image height, the body (1.9 m tall around y = -0.1) filling the height.
Camera photo_camera(int w, int h) {
  Camera c = Camera::front_view(w, h, 5000.0 * h / 512.0);
  c.cx = 0.5 * (w - 1);
  c.cy = 0.5 * (h - 1);
  c.t = {0.0, -0.1, c.fy * 1.9 / h};
  return c;
}

std::string size_str(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

ImageU8 photo_image(const PhotoInputs& p) { return ImageU8{p.width, p.height, 3, p.rgb}; }


// The mask as the tinted overlay the viewport draws.
void show_mask(AppState& s) {
  SessionView& v = s.session;
  const MaskImage& m = s.photo.mask;
  v.mask_rgba.assign(m.data.size() * 4, 0);
  for (size_t i = 0; i < m.data.size(); ++i) {
    uint8_t* q = &v.mask_rgba[i * 4];
    q[0] = 40, q[1] = 220, q[2] = 90, q[3] = m.data[i] ? 255 : 0;
  }
  ++v.mask_version;
}

// The world point of pixel (u, v) at the body's depth (the camera translation's z).
glm::vec3 on_ray(const Camera& c, float u, float v) {
  const auto w = c.unproject(u, v, std::max(0.1, c.t[2]));
  return glm::vec3(float(w[0]), float(w[1]), float(w[2]));
}

// The current person's keypoints (and skeleton) on their camera rays.
void show_keypoints(AppState& s) {
  SessionView& v = s.session;
  v.keypoints_px.clear();
  v.keypoints_world.clear();
  v.keypoint_lines_world.clear();
  v.selected_keypoint = -1;
  const PersonKeypoints* p = current_person(s);
  if (p) {
    std::vector<int> shown(kBody25Count, -1);
    for (int k = 0; k < kBody25Count; ++k) {
      const Keypoint& kp = p->points[k];
      if (kp.confidence <= 0) continue;
      shown[k] = static_cast<int>(v.keypoints_px.size() / 3);
      if (k == s.photo.selected) v.selected_keypoint = shown[k];
      v.keypoints_px.insert(v.keypoints_px.end(), {kp.x, kp.y, kp.confidence});
      const glm::vec3 w = on_ray(v.camera, kp.x, kp.y);
      v.keypoints_world.insert(v.keypoints_world.end(), {w.x, w.y, w.z});
    }
    for (const auto& e : body25_edges()) {
      if (shown[e[0]] < 0 || shown[e[1]] < 0) continue;
      for (int k : e) {
        const glm::vec3 w = on_ray(v.camera, p->points[k].x, p->points[k].y);
        v.keypoint_lines_world.insert(v.keypoint_lines_world.end(), {w.x, w.y, w.z});
      }
    }
  }
  ++v.keypoints_version;
}

bool need_photo(AppState& s, std::string& error) {
  if (!s.photo.rgb.empty()) return true;
  error = "load a photo first (Input step)";
  return false;
}

void paint_disc(MaskImage& m, int cx, int cy, int r, uint8_t value) {
  for (int y = std::max(0, cy - r); y <= std::min(m.height - 1, cy + r); ++y)
    for (int x = std::max(0, cx - r); x <= std::min(m.width - 1, cx + r); ++x)
      if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r) m.data[size_t(y) * m.width + x] = value;
}

void push_keypoint_undo(PhotoInputs& p) {
  if (p.people.empty()) return;
  p.keypoint_undo.push_back(p.people[p.person].points);
  while (p.keypoint_undo.size() > PhotoInputs::kKeypointUndo) p.keypoint_undo.pop_front();
}

}  // namespace


bool is_photo_step(int step) {
  return step == step_index("Input") || step == step_index("Mask") || step == step_index("Keypoints");
}

const std::vector<std::array<int, 2>>& body25_edges() {
  static const std::vector<std::array<int, 2>> e = {
      {1, 0},   {0, 15},  {15, 17}, {0, 16},  {16, 18}, {1, 2},   {2, 3},   {3, 4},
      {1, 5},   {5, 6},   {6, 7},   {1, 8},   {8, 9},   {9, 10},  {10, 11}, {11, 24},
      {11, 22}, {22, 23}, {8, 12},  {12, 13}, {13, 14}, {14, 21}, {14, 19}, {19, 20}};
  return e;
}

// ---------------------------------------------------------------- photo

bool load_photo(AppState& s, const std::string& path, int frame) {
  namespace fs = std::filesystem;
  PhotoInputs& p = s.photo;
  p.attempted = true;
  try {
    if (path.empty()) throw_error("photo", "no file given: an image, an image folder or a video");
    if (!fs::exists(path)) throw_error(path, "file not found (expected an image, an image folder or a video)");
    std::vector<std::string> folder;
    std::string file = path;
    int count = 1;
    ImageU8 img;
    const bool video = !fs::is_directory(path) && is_video_file(path);
    if (fs::is_directory(path)) {
      folder = list_image_folder(path);
      if (folder.empty()) throw_error(path, "image folder without images (png, jpg, jpeg, bmp, tif, tiff, webp)");
      count = static_cast<int>(folder.size());
      frame = std::clamp(frame, 0, count - 1);
      file = folder[frame];
      img = load_image(file);
    } else if (video) {
      count = video_frame_count(path);
      if (count <= 0) throw_error(path, "video without frames");
      frame = std::clamp(frame, 0, count - 1);
      img = read_video_frame(path, frame);
    } else {
      frame = 0;
      img = load_image(path);
    }
    const bool same_size = img.width == p.width && img.height == p.height;
    p.source = path;
    p.image_file = file;
    p.folder = std::move(folder);
    p.is_video = video;
    p.frame = frame;
    p.frame_count = count;
    p.width = img.width;
    p.height = img.height;
    p.rgb = std::move(img.data);
    p.error.clear();
    if (!same_size && !p.mask.empty()) {
      log_warning("mask ", size_str(p.mask.width, p.mask.height), " dropped: the photo is ", size_str(p.width, p.height));
      p.mask = {};
      p.mask_undo.clear();
      p.mask_source.clear();
    }
    // Show it now, through the working camera (a fitted session of another photo is closed).
    SessionView v;
    v.camera = photo_camera(p.width, p.height);
    v.image_width = p.width;
    v.image_height = p.height;
    v.image_rgba.assign(size_t(p.width) * p.height * 4, 255);
    for (size_t i = 0; i < size_t(p.width) * p.height; ++i)
      for (int c = 0; c < 3; ++c) v.image_rgba[i * 4 + c] = p.rgb[i * 3 + c];
    v.show_image = s.session.show_image;
    v.show_mask = s.session.show_mask;
    v.show_keypoints = s.session.show_keypoints;
    v.mask_alpha = s.session.mask_alpha;
    v.version = s.session.version + 1;
    v.mask_version = s.session.mask_version;
    v.keypoints_version = s.session.keypoints_version;
    s.session = std::move(v);
    p.shown_session = s.session.version;
    show_mask(s);
    show_keypoints(s);
    s.view.image_view = true;
    s.steps["Input"] = StepState::Done;
    log_info("photo ", file, video ? " frame " + std::to_string(frame) : std::string(), ": ", size_str(p.width, p.height));
    return true;
  } catch (const std::exception& e) {
    p.error = e.what();
    log_warning(p.error);
    return false;
  }
}

bool set_photo_frame(AppState& s, int frame) {
  if (s.photo.source.empty()) return false;
  return load_photo(s, s.photo.source, frame);
}

void load_photo_inputs(AppState& s) {
  const FitRun& f = s.fit;
  const std::string image = f.image.empty() ? asset_path("samples/sample.png") : f.image;
  const std::string mask = f.mask.empty() ? asset_path("samples/sample_mask.png") : f.mask;
  const std::string kps = f.keypoints.empty() ? asset_path("samples/sample_keypoints.json") : f.keypoints;
  if (!load_photo(s, image)) return;
  if (std::filesystem::exists(mask)) import_mask(s, mask);
  if (std::filesystem::exists(kps)) import_keypoints(s, kps);
}

void update_photo(AppState& s) {
  PhotoInputs& p = s.photo;
  if (!p.attempted && s.session.dir.empty() && is_photo_step(s.current_step)) load_photo_inputs(s);
  // The fit's session opened (same photo, its fitted camera): the edited overlays on its rays.
  if (p.shown_session != s.session.version && !s.session.dir.empty() && s.session.dir == s.fit.last_out_dir &&
      s.session.image_width == p.width && s.session.image_height == p.height) {
    p.shown_session = s.session.version;
    if (!p.mask.empty()) show_mask(s);
    if (!p.people.empty()) show_keypoints(s);
  }
  MaskImage m;
  if (p.grabcut_result.take_if_newer(p.grabcut_seen, m)) {
    if (m.width == p.width && m.height == p.height) {
      set_mask(s, std::move(m));
      log_info("GrabCut: ", p.mask.count(), " mask pixels");
    }
  }
  if (!p.grabcut_reported && !p.grabcut_job.running()) {
    p.grabcut_reported = true;
    if (p.grabcut_job.state() == Job::State::Failed) {
      p.mask_error = "GrabCut failed: " + p.grabcut_job.error();
      log_warning(p.mask_error);
    }
  }
}

// ---------------------------------------------------------------- mask

bool import_mask(AppState& s, const std::string& path) {
  PhotoInputs& p = s.photo;
  try {
    std::string err;
    if (!need_photo(s, err)) throw_error(path, err);
    MaskOptions opt;
    opt.format = static_cast<MaskFormat>(std::clamp(p.mask_format, 0, 3));
    opt.classes = p.mask_classes;
    // pd::Error for an unreadable file, a size other than the photo's, an empty mask.
    const Mask m = load_cloth_mask(path, opt, p.width, p.height);
    set_mask(s, m);
    p.mask_source = path;
    p.mask_edited = false;
    p.mask_error.clear();
    s.steps["Mask"] = StepState::Done;
    log_info("mask ", path, " (", mask_format_name(opt.format), "): ", m.count(), " cloth pixels");
    return true;
  } catch (const std::exception& e) {
    p.mask_error = e.what();
    log_warning(p.mask_error);
    return false;
  }
}

bool save_mask_file(AppState& s, const std::string& path) {
  PhotoInputs& p = s.photo;
  try {
    if (p.mask.empty()) throw_error(path, "no mask to save");
    save_mask(path, p.mask);  // atomic
    p.mask_error.clear();
    log_info("mask saved to ", path);
    return true;
  } catch (const std::exception& e) {
    p.mask_error = e.what();
    log_warning(p.mask_error);
    return false;
  }
}

void set_mask(AppState& s, MaskImage m) {
  PhotoInputs& p = s.photo;
  if (!p.mask.empty()) {
    p.mask_undo.push_back(std::move(p.mask));
    while (p.mask_undo.size() > PhotoInputs::kMaskUndo) p.mask_undo.pop_front();
  }
  p.mask = std::move(m);
  p.mask_edited = true;
  show_mask(s);
}

bool undo_mask(AppState& s) {
  PhotoInputs& p = s.photo;
  if (p.mask_undo.empty()) return false;
  p.mask = std::move(p.mask_undo.back());
  p.mask_undo.pop_back();
  p.mask_edited = true;
  show_mask(s);
  return true;
}

bool grabcut_running(const AppState& s) { return s.photo.grabcut_job.running(); }

bool start_grabcut(AppState& s, std::array<int, 4> box) {
  PhotoInputs& p = s.photo;
  try {
    std::string err;
    if (!need_photo(s, err)) throw_error("GrabCut", err);
    if (p.grabcut_job.running()) throw_error("GrabCut", "already running");
    const bool from_box = box != std::array<int, 4>{0, 0, 0, 0};
    if (from_box) {
      box = {std::clamp(std::min(box[0], box[2]), 0, p.width), std::clamp(std::min(box[1], box[3]), 0, p.height),
             std::clamp(std::max(box[0], box[2]), 0, p.width), std::clamp(std::max(box[1], box[3]), 0, p.height)};
      if (box[2] - box[0] < 4 || box[3] - box[1] < 4)
        throw_error("GrabCut", "the box is too small (" + size_str(box[2] - box[0], box[3] - box[1]) +
                                   " px): drag a box around the clothing");
      p.box = box;
      p.strokes.clear();
    } else if (p.mask.empty()) {
      throw_error("GrabCut", "no mask to refine: drag a box first");
    }
    auto image = std::make_shared<ImageU8>(photo_image(p));
    auto init = std::make_shared<Mask>(p.mask);
    GrabCutInput in;
    if (from_box) in.box = box;
    in.stroke_radius = p.brush_px;
    for (const auto& st : p.strokes) (st[2] ? in.foreground_strokes : in.background_strokes).push_back({st[0], st[1]});
    const bool use_init = !from_box;
    Snapshot<MaskImage>* out = &p.grabcut_result;
    p.mask_error.clear();
    p.grabcut_reported = false;
    p.grabcut_job.start("GrabCut", [image, init, in, use_init, out](JobContext& ctx) {
      GrabCutInput gi = in;
      if (use_init) gi.init = init.get();
      const Mask m = grabcut_mask(*image, gi);
      ctx.check_cancelled();
      out->publish(m);
    });
    return true;
  } catch (const std::exception& e) {
    p.mask_error = e.what();
    log_warning(p.mask_error);
    return false;
  }
}

void mask_stroke_begin(AppState& s, int x, int y, bool foreground) {
  PhotoInputs& p = s.photo;
  if (p.rgb.empty()) return;
  MaskImage m = p.mask.empty() ? MaskImage{p.width, p.height, std::vector<uint8_t>(size_t(p.width) * p.height, 0)} : p.mask;
  set_mask(s, std::move(m));  // the stroke is one undo step
  p.stroking = true;
  p.stroke_last = {x, y};
  p.strokes.push_back({x, y, foreground ? 1 : 0});
  paint_disc(p.mask, x, y, p.brush_px, foreground ? 1 : 0);
  show_mask(s);
}

void mask_stroke_to(AppState& s, int x, int y) {
  PhotoInputs& p = s.photo;
  if (!p.stroking || p.strokes.empty()) return;
  const bool fg = p.strokes.back()[2] != 0;
  const int dx = x - p.stroke_last[0], dy = y - p.stroke_last[1];
  const int steps = std::max(1, static_cast<int>(std::ceil(std::hypot(dx, dy) / std::max(1.0, 0.5 * p.brush_px))));
  for (int i = 1; i <= steps; ++i) {
    const int px = p.stroke_last[0] + dx * i / steps, py = p.stroke_last[1] + dy * i / steps;
    paint_disc(p.mask, px, py, p.brush_px, fg ? 1 : 0);
    p.strokes.push_back({px, py, fg ? 1 : 0});
  }
  p.stroke_last = {x, y};
  show_mask(s);
}

void mask_stroke_end(AppState& s) { s.photo.stroking = false; }

void mask_tool_press(AppState& s, float x, float y) {
  PhotoInputs& p = s.photo;
  const int ix = static_cast<int>(std::lround(x)), iy = static_cast<int>(std::lround(y));
  if (p.tool == MaskTool::Box) {
    p.box = {ix, iy, ix, iy};
    p.box_dragging = true;
  } else {
    mask_stroke_begin(s, ix, iy, p.tool == MaskTool::Foreground);
  }
}

void mask_tool_drag(AppState& s, float x, float y) {
  PhotoInputs& p = s.photo;
  const int ix = static_cast<int>(std::lround(x)), iy = static_cast<int>(std::lround(y));
  if (p.box_dragging) {
    p.box[2] = ix, p.box[3] = iy;
  } else if (p.stroking) {
    mask_stroke_to(s, ix, iy);
  }
}

void mask_tool_release(AppState& s, float x, float y) {
  PhotoInputs& p = s.photo;
  if (p.box_dragging) {
    mask_tool_drag(s, x, y);
    p.box_dragging = false;
    start_grabcut(s, p.box);
  } else if (p.stroking) {
    mask_stroke_to(s, static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y)));
    mask_stroke_end(s);
  }
}

// ---------------------------------------------------------------- keypoints

PersonKeypoints* current_person(AppState& s) {
  PhotoInputs& p = s.photo;
  if (p.people.empty()) return nullptr;
  p.person = std::clamp(p.person, 0, static_cast<int>(p.people.size()) - 1);
  return &p.people[p.person];
}

bool import_keypoints(AppState& s, const std::string& path) {
  PhotoInputs& p = s.photo;
  try {
    std::vector<PersonKeypoints> people = read_openpose_people(path);  // pd::Error naming file + field
    if (people.empty()) throw_error(path, "field 'people' is empty: no person in the file");
    // The largest person, as the fit picks by default (read_openpose with index -1).
    const PersonKeypoints largest = read_openpose(path, -1);
    int pick = 0;
    for (size_t i = 0; i < people.size(); ++i)
      if (people[i].bbox() == largest.bbox() && people[i].num_detected() == largest.num_detected()) {
        pick = static_cast<int>(i);
        break;
      }
    p.people = std::move(people);
    p.person = pick;
    p.keypoints_source = path;
    p.keypoints_edited = false;
    p.keypoint_undo.clear();
    p.dragging = p.selected = -1;
    p.placing = false;
    p.keypoints_error.clear();
    s.steps["Keypoints"] = StepState::Done;
    show_keypoints(s);
    log_info("keypoints ", path, ": ", p.people.size(), " people, person ", pick, " (",
             p.people[pick].num_detected(), " detected)");
    return true;
  } catch (const std::exception& e) {
    p.keypoints_error = e.what();
    log_warning(p.keypoints_error);
    return false;
  }
}

bool select_person(AppState& s, int index) {
  PhotoInputs& p = s.photo;
  if (index < 0 || index >= static_cast<int>(p.people.size())) return false;
  p.person = index;
  p.keypoint_undo.clear();
  p.dragging = p.selected = -1;
  p.keypoints_edited = true;
  show_keypoints(s);
  return true;
}

bool save_keypoints_file(AppState& s, const std::string& path) {
  PhotoInputs& p = s.photo;
  try {
    if (p.people.empty()) throw_error(path, "no keypoints to save");
    write_openpose(path, p.people);  // atomic
    p.keypoints_error.clear();
    log_info("keypoints saved to ", path);
    return true;
  } catch (const std::exception& e) {
    p.keypoints_error = e.what();
    log_warning(p.keypoints_error);
    return false;
  }
}

int keypoint_at(const AppState& s, float x, float y, float radius_px) {
  const PhotoInputs& p = s.photo;
  if (p.people.empty()) return -1;
  const PersonKeypoints& pk = p.people[std::clamp(p.person, 0, static_cast<int>(p.people.size()) - 1)];
  int best = -1;
  float best_d = radius_px * radius_px;
  for (int k = 0; k < kBody25Count; ++k) {
    const Keypoint& kp = pk.points[k];
    if (kp.confidence <= 0) continue;
    const float d = (kp.x - x) * (kp.x - x) + (kp.y - y) * (kp.y - y);
    if (d <= best_d) best_d = d, best = k;
  }
  return best;
}

void set_keypoint(AppState& s, int index, float x, float y, float confidence) {
  PersonKeypoints* pk = current_person(s);
  if (!pk || index < 0 || index >= kBody25Count) return;
  push_keypoint_undo(s.photo);
  pk->points[index] = {x, y, confidence};
  s.photo.keypoints_edited = true;
  show_keypoints(s);
}

void keypoint_press(AppState& s, float x, float y, float radius_px) {
  PhotoInputs& p = s.photo;
  PersonKeypoints* pk = current_person(s);
  if (!pk) return;
  if (p.placing && p.selected >= 0) {
    p.placing = false;
    set_keypoint(s, p.selected, x, y, 1.0f);
    return;
  }
  const int k = keypoint_at(s, x, y, radius_px);
  p.selected = k;
  if (k >= 0) {
    push_keypoint_undo(p);  // the whole drag is one undo step
    p.dragging = k;
  }
  show_keypoints(s);
}

void keypoint_drag(AppState& s, float x, float y) {
  PhotoInputs& p = s.photo;
  PersonKeypoints* pk = current_person(s);
  if (!pk || p.dragging < 0) return;
  pk->points[p.dragging].x = std::clamp(x, 0.0f, float(std::max(0, p.width - 1)));
  pk->points[p.dragging].y = std::clamp(y, 0.0f, float(std::max(0, p.height - 1)));
  p.keypoints_edited = true;
  show_keypoints(s);
}

void keypoint_release(AppState& s) { s.photo.dragging = -1; }

bool undo_keypoints(AppState& s) {
  PhotoInputs& p = s.photo;
  PersonKeypoints* pk = current_person(s);
  if (!pk || p.keypoint_undo.empty()) return false;
  pk->points = p.keypoint_undo.back();
  p.keypoint_undo.pop_back();
  p.dragging = -1;
  show_keypoints(s);
  return true;
}

}  // namespace pd::ui
