// Mask step logic (no ImGui): the cloth mask on the photo - import in every core/io/mask.h
// format, GrabCut job from a box, brush strokes, undo, atomic save; shown through s.overlays.
#include "ui/mask_edit.h"

#include <algorithm>
#include <cmath>

#include "core/io/image.h"
#include "core/io/mask.h"
#include "core/util/error.h"
#include "ui/app_state.h"

namespace pd::ui {
namespace {

std::string size_str(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

ImageU8 photo_image(const PhotoInputs& ph) { return ImageU8{ph.width, ph.height, 3, ph.rgb}; }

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

}  // namespace


bool import_mask(AppState& s, const std::string& path) {
  const PhotoInputs& ph = s.photo;
  MaskEdit& p = s.mask_edit;
  try {
    std::string err;
    if (!need_photo(s, err)) throw_error(path, err);
    MaskOptions opt;
    opt.format = static_cast<MaskFormat>(std::clamp(p.mask_format, 0, 3));
    opt.classes = p.mask_classes;
    // pd::Error for an unreadable file, a size other than the photo's, an empty mask.
    const Mask m = load_cloth_mask(path, opt, ph.width, ph.height);
    set_mask(s, m);
    p.mask_source = path;
    p.mask_edited = false;
    p.mask_error.clear();
    s.steps[Step::Mask] = StepState::Done;
    log_info("mask ", path, " (", mask_format_name(opt.format), "): ", m.count(), " cloth pixels");
    return true;
  } catch (const std::exception& e) {
    p.mask_error = e.what();
    log_warning(p.mask_error);
    return false;
  }
}

bool save_mask_file(AppState& s, const std::string& path) {
  MaskEdit& p = s.mask_edit;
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
  MaskEdit& p = s.mask_edit;
  if (!p.mask.empty()) {
    p.mask_undo.push_back(std::move(p.mask));
    while (p.mask_undo.size() > MaskEdit::kMaskUndo) p.mask_undo.pop_front();
  }
  p.mask = std::move(m);
  p.mask_edited = true;
  show_mask(s);
}

bool undo_mask(AppState& s) {
  MaskEdit& p = s.mask_edit;
  if (p.mask_undo.empty()) return false;
  p.mask = std::move(p.mask_undo.back());
  p.mask_undo.pop_back();
  p.mask_edited = true;
  show_mask(s);
  return true;
}

bool grabcut_running(const AppState& s) { return s.mask_edit.grabcut_job.running(); }

bool start_grabcut(AppState& s, std::array<int, 4> box) {
  const PhotoInputs& ph = s.photo;
  MaskEdit& p = s.mask_edit;
  try {
    std::string err;
    if (!need_photo(s, err)) throw_error("GrabCut", err);
    if (p.grabcut_job.running()) throw_error("GrabCut", "already running");
    const bool from_box = box != std::array<int, 4>{0, 0, 0, 0};
    if (from_box) {
      box = {std::clamp(std::min(box[0], box[2]), 0, ph.width), std::clamp(std::min(box[1], box[3]), 0, ph.height),
             std::clamp(std::max(box[0], box[2]), 0, ph.width), std::clamp(std::max(box[1], box[3]), 0, ph.height)};
      if (box[2] - box[0] < 4 || box[3] - box[1] < 4)
        throw_error("GrabCut", "the box is too small (" + size_str(box[2] - box[0], box[3] - box[1]) +
                                   " px): drag a box around the clothing");
      p.box = box;
      p.strokes.clear();
    } else if (p.mask.empty()) {
      throw_error("GrabCut", "no mask to refine: drag a box first");
    }
    auto image = std::make_shared<ImageU8>(photo_image(ph));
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
  const PhotoInputs& ph = s.photo;
  MaskEdit& p = s.mask_edit;
  if (ph.rgb.empty()) return;
  MaskImage m = p.mask.empty() ? MaskImage{ph.width, ph.height, std::vector<uint8_t>(size_t(ph.width) * ph.height, 0)} : p.mask;
  set_mask(s, std::move(m));  // the stroke is one undo step
  p.stroking = true;
  p.stroke_last = {x, y};
  p.strokes.push_back({x, y, foreground ? 1 : 0});
  paint_disc(p.mask, x, y, p.brush_px, foreground ? 1 : 0);
  show_mask(s);
}

void mask_stroke_to(AppState& s, int x, int y) {
  MaskEdit& p = s.mask_edit;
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

void mask_stroke_end(AppState& s) { s.mask_edit.stroking = false; }

void mask_tool_press(AppState& s, float x, float y) {
  MaskEdit& p = s.mask_edit;
  const int ix = static_cast<int>(std::lround(x)), iy = static_cast<int>(std::lround(y));
  if (p.tool == MaskTool::Box) {
    p.box = {ix, iy, ix, iy};
    p.box_dragging = true;
  } else {
    mask_stroke_begin(s, ix, iy, p.tool == MaskTool::Foreground);
  }
}

void mask_tool_drag(AppState& s, float x, float y) {
  MaskEdit& p = s.mask_edit;
  const int ix = static_cast<int>(std::lround(x)), iy = static_cast<int>(std::lround(y));
  if (p.box_dragging) {
    p.box[2] = ix, p.box[3] = iy;
  } else if (p.stroking) {
    mask_stroke_to(s, ix, iy);
  }
}

void mask_tool_release(AppState& s, float x, float y) {
  MaskEdit& p = s.mask_edit;
  if (p.box_dragging) {
    mask_tool_drag(s, x, y);
    p.box_dragging = false;
    start_grabcut(s, p.box);
  } else if (p.stroking) {
    mask_stroke_to(s, static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y)));
    mask_stroke_end(s);
  }
}

void update_grabcut(AppState& s) {
  const PhotoInputs& ph = s.photo;
  MaskEdit& p = s.mask_edit;
  MaskImage m;
  if (p.grabcut_result.take_if_newer(p.grabcut_seen, m)) {
    if (m.width == ph.width && m.height == ph.height) {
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

}  // namespace pd::ui
