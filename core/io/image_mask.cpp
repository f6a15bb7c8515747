#include <algorithm>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/io/mask.h"
#include "core/util/error.h"
#include "core/util/log.h"

namespace pd {

size_t Mask::count() const {
  size_t n = 0;
  for (uint8_t v : data) n += v != 0;
  return n;
}

std::array<int, 4> Mask::bbox() const {
  int x0 = width, y0 = height, x1 = -1, y1 = -1;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (at(x, y)) {
        x0 = std::min(x0, x);
        y0 = std::min(y0, y);
        x1 = std::max(x1, x);
        y1 = std::max(y1, y);
      }
  if (x1 < 0) return {0, 0, 0, 0};
  return {x0, y0, x1 + 1, y1 + 1};
}

MaskFormat parse_mask_format(const std::string& name) {
  if (name == "auto") return MaskFormat::Auto;
  if (name == "binary") return MaskFormat::Binary;
  if (name == "labels" || name == "parsing") return MaskFormat::Labels;
  if (name == "rgba" || name == "alpha-minus-red") return MaskFormat::RgbaAlphaMinusRed;
  throw_error("mask format '" + name + "'", "expected one of auto, binary, labels, rgba");
}

const char* mask_format_name(MaskFormat f) {
  switch (f) {
    case MaskFormat::Auto: return "auto";
    case MaskFormat::Binary: return "binary";
    case MaskFormat::Labels: return "labels";
    case MaskFormat::RgbaAlphaMinusRed: return "rgba";
  }
  return "?";
}

std::array<uint8_t, 3> parsing_palette_color(int index) {
  // Bit-interleaved palette: bit k of the index goes to bit (7 - k/3) of channel k%3.
  std::array<uint8_t, 3> c{0, 0, 0};
  int id = index;
  for (int shift = 7; shift >= 0 && id; --shift) {
    for (int ch = 0; ch < 3; ++ch) c[ch] |= uint8_t(((id >> ch) & 1) << shift);
    id >>= 3;
  }
  return c;
}

namespace {

bool is_grey(const ImageU8& img) {
  if (img.channels == 1) return true;
  if (img.channels < 3) return false;
  for (size_t i = 0; i + 2 < img.data.size(); i += img.channels)
    if (img.data[i] != img.data[i + 1] || img.data[i] != img.data[i + 2]) return false;
  return true;
}

Mask make_mask(const ImageU8& img) {
  Mask m;
  m.width = img.width;
  m.height = img.height;
  m.data.assign(size_t(img.width) * img.height, 0);
  return m;
}

// Map palette colour -> label id for the 20 parsing classes (0..19), or -1.
int palette_id(uint8_t r, uint8_t g, uint8_t b) {
  static const std::map<uint32_t, int> table = [] {
    std::map<uint32_t, int> t;
    for (int i = 0; i < 20; ++i) {
      auto c = parsing_palette_color(i);
      t[(uint32_t(c[0]) << 16) | (uint32_t(c[1]) << 8) | c[2]] = i;
    }
    return t;
  }();
  auto it = table.find((uint32_t(r) << 16) | (uint32_t(g) << 8) | b);
  return it == table.end() ? -1 : it->second;
}

bool is_palette_image(const ImageU8& img) {
  if (img.channels != 3 || is_grey(img)) return false;
  for (size_t i = 0; i < img.data.size(); i += 3)
    if (palette_id(img.data[i], img.data[i + 1], img.data[i + 2]) < 0) return false;
  return true;
}

}  // namespace

Mask mask_from_labels(const ImageU8& labels, const std::vector<int>& classes) {
  Mask m = make_mask(labels);
  bool lut[256] = {};
  for (int c : classes)
    if (c >= 0 && c < 256) lut[c] = true;
  bool palette = is_palette_image(labels);
  for (int y = 0; y < labels.height; ++y)
    for (int x = 0; x < labels.width; ++x) {
      int id = palette ? palette_id(labels.at(x, y, 0), labels.at(x, y, 1), labels.at(x, y, 2)) : labels.at(x, y, 0);
      m.at(x, y) = id >= 0 && lut[id];
    }
  return m;
}

namespace {

// The RGB (or grey) part of an RGBA image, dropping the alpha channel.
ImageU8 drop_alpha(const ImageU8& img) {
  ImageU8 out;
  out.width = img.width;
  out.height = img.height;
  out.channels = 3;
  out.data.resize(size_t(img.width) * img.height * 3);
  for (size_t i = 0, n = size_t(img.width) * img.height; i < n; ++i)
    for (int c = 0; c < 3; ++c) out.data[3 * i + c] = img.data[4 * i + c];
  return out;
}

bool channel_varies(const ImageU8& img, int c) {
  for (size_t i = img.channels + c; i < img.data.size(); i += img.channels)
    if (img.data[i] != img.data[c]) return true;
  return false;
}

}  // namespace

Mask mask_from_image(const ImageU8& img_in, const MaskOptions& opt, const std::string& where) {
  if (img_in.empty() || img_in.width <= 0 || img_in.height <= 0) throw_error(where, "empty image (0 pixels)");
  MaskFormat f = opt.format;
  const ImageU8* src = &img_in;
  ImageU8 rgb;
  if (f == MaskFormat::Auto && img_in.channels == 4) {
    // Alpha minus red only when both alpha and colour carry something: an opaque RGBA or
    // grey+alpha PNG (alpha constant) is its colour part; a varying alpha over a constant
    // colour is itself the mask; a grey+alpha image is its grey where opaque. Each of those
    // is then read by the rules below (labels or binary).
    const bool alpha_varies = channel_varies(img_in, 3);
    const bool colour_varies = channel_varies(img_in, 0) || channel_varies(img_in, 1) || channel_varies(img_in, 2);
    const ImageU8 colour = drop_alpha(img_in);
    if (!alpha_varies) {
      rgb = colour;
    } else if (!colour_varies || is_grey(colour)) {
      rgb.width = img_in.width;
      rgb.height = img_in.height;
      rgb.channels = 1;
      rgb.data.resize(size_t(rgb.width) * rgb.height);
      for (size_t i = 0; i < rgb.data.size(); ++i) {
        const uint8_t a = img_in.data[4 * i + 3];
        rgb.data[i] = !colour_varies ? a : (a > opt.threshold ? img_in.data[4 * i] : 0);
      }
    } else {
      f = MaskFormat::RgbaAlphaMinusRed;
    }
    if (f == MaskFormat::Auto) src = &rgb;
    else src = &img_in;
  }
  const ImageU8& img = *src;
  if (f == MaskFormat::Auto) {
    if (is_grey(img)) {
      std::set<int> values;
      for (size_t i = 0; i < img.data.size(); i += img.channels) values.insert(img.data[i]);
      bool small = *values.rbegin() <= 19;
      bool only01 = values.size() <= 2 && *values.rbegin() <= 1;
      f = (small && !only01) ? MaskFormat::Labels : MaskFormat::Binary;
    } else if (is_palette_image(img)) {
      f = MaskFormat::Labels;
    } else {
      f = MaskFormat::Binary;
    }
    log_debug(where, ": mask format detected as ", mask_format_name(f));
  }
  Mask m = make_mask(img);
  switch (f) {
    case MaskFormat::Labels:
      if (img.channels == 4) throw_error(where, "label map expected (1 or 3 channels), got RGBA");
      m = mask_from_labels(img, opt.classes);
      break;
    case MaskFormat::RgbaAlphaMinusRed:
      if (img.channels != 4) throw_error(where, "RGBA mask expected (alpha minus red), got " +
                                                    std::to_string(img.channels) + " channels");
      for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
          m.at(x, y) = int(img.at(x, y, 3)) - int(img.at(x, y, 0)) > opt.threshold;
      break;
    case MaskFormat::Binary:
    case MaskFormat::Auto: {
      // A {0,1} mask is scaled so threshold 127 still works.
      int maxv = 0;
      for (uint8_t v : img.data) maxv = std::max<int>(maxv, v);
      int thr = maxv <= 1 ? 0 : opt.threshold;
      int nc = std::min(img.channels, 3);
      for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
          bool on = false;
          for (int c = 0; c < nc; ++c) on |= img.at(x, y, c) > thr;
          m.at(x, y) = on;
        }
      break;
    }
  }
  const size_t on = m.count();
  if (!opt.allow_empty && on == 0)
    throw_error(where, std::string("the mask is empty (no cloth pixels; format ") + mask_format_name(f) +
                           (f == MaskFormat::Labels ? ", check the clothing classes" : "") + ")");
  if (on == m.data.size() && m.data.size() > 1)
    log_warning(where, ": the mask covers the whole image (every pixel is cloth, format ", mask_format_name(f),
                "): is it inverted, or the wrong file?");
  return m;
}

Mask load_cloth_mask(const std::string& path, const MaskOptions& opt, int ew, int eh) {
  ImageU8 img = load_image(path, /*keep_channels=*/true);
  if ((ew > 0 && img.width != ew) || (eh > 0 && img.height != eh))
    throw_error(path, "mask size " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                          " differs from the image size " + std::to_string(ew) + "x" + std::to_string(eh));
  return mask_from_image(img, opt, path);
}

ImageU8 mask_to_image(const Mask& m) {
  ImageU8 img;
  img.width = m.width;
  img.height = m.height;
  img.channels = 1;
  img.data.resize(m.data.size());
  for (size_t i = 0; i < m.data.size(); ++i) img.data[i] = m.data[i] ? 255 : 0;
  return img;
}

void save_mask(const std::string& path, const Mask& mask) { save_image(path, mask_to_image(mask)); }

Mask resize_mask(const Mask& mask, int width, int height, bool area) {
  ImageU8 r = resize_image(mask_to_image(mask), width, height, /*nearest=*/!area);
  Mask m = make_mask(r);
  for (size_t i = 0; i < r.data.size(); ++i) m.data[i] = r.data[i] > 127;
  return m;
}

Mask crop_mask(const Mask& mask, const CropTransform& crop) {
  ImageU8 r = apply_crop(mask_to_image(mask), crop, /*nearest=*/true);
  Mask m = make_mask(r);
  for (size_t i = 0; i < r.data.size(); ++i) m.data[i] = r.data[i] > 127;
  return m;
}

double mask_iou(const Mask& a, const Mask& b) {
  if (a.width != b.width || a.height != b.height)
    throw_error("mask_iou", "masks differ in size: " + std::to_string(a.width) + "x" + std::to_string(a.height) +
                                " vs " + std::to_string(b.width) + "x" + std::to_string(b.height));
  size_t inter = 0, uni = 0;
  for (size_t i = 0; i < a.data.size(); ++i) {
    inter += a.data[i] && b.data[i];
    uni += a.data[i] || b.data[i];
  }
  return uni == 0 ? 1.0 : double(inter) / double(uni);
}

double mask_outside_fraction(const Mask& pred, const Mask& mask) {
  if (pred.width != mask.width || pred.height != mask.height)
    throw_error("mask_outside_fraction", "masks differ in size: " + std::to_string(pred.width) + "x" +
                                             std::to_string(pred.height) + " vs " + std::to_string(mask.width) + "x" +
                                             std::to_string(mask.height));
  size_t set = 0, outside = 0;
  for (size_t i = 0; i < pred.data.size(); ++i) {
    set += pred.data[i] != 0;
    outside += pred.data[i] && !mask.data[i];
  }
  return set == 0 ? 0.0 : double(outside) / double(set);
}

ImageU8 overlay_mask(const ImageU8& image, const Mask& mask, std::array<uint8_t, 3> rgb, float alpha) {
  if (image.width != mask.width || image.height != mask.height)
    throw_error("overlay_mask", "mask size differs from the image size");
  ImageU8 out;
  out.width = image.width;
  out.height = image.height;
  out.channels = 3;
  out.data.resize(size_t(out.width) * out.height * 3);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      for (int c = 0; c < 3; ++c) {
        float v = image.at(x, y, image.channels >= 3 ? c : 0);
        if (mask.at(x, y)) v = (1 - alpha) * v + alpha * rgb[c];
        out.at(x, y, c) = uint8_t(std::clamp(v + 0.5f, 0.f, 255.f));
      }
  return out;
}

Mask grabcut_mask(const ImageU8& image, const GrabCutInput& in) {
  if (image.empty()) throw_error("grabcut_mask", "empty image");
  cv::Mat rgb(image.height, image.width, CV_8UC3);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      auto* p = rgb.ptr<uint8_t>(y) + 3 * x;
      for (int c = 0; c < 3; ++c) p[2 - c] = image.at(x, y, image.channels >= 3 ? c : 0);  // BGR
    }
  cv::Mat gc(image.height, image.width, CV_8UC1, cv::Scalar(cv::GC_BGD));
  bool has_box = in.box[2] > in.box[0] && in.box[3] > in.box[1];
  if (in.init) {
    if (in.init->width != image.width || in.init->height != image.height)
      throw_error("grabcut_mask", "initial mask size differs from the image size");
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x) gc.at<uint8_t>(y, x) = in.init->at(x, y) ? cv::GC_PR_FGD : cv::GC_PR_BGD;
  } else if (has_box) {
    int x0 = std::clamp(in.box[0], 0, image.width), x1 = std::clamp(in.box[2], 0, image.width);
    int y0 = std::clamp(in.box[1], 0, image.height), y1 = std::clamp(in.box[3], 0, image.height);
    if (x1 <= x0 || y1 <= y0) throw_error("grabcut_mask", "the box lies outside the image");
    gc(cv::Rect(x0, y0, x1 - x0, y1 - y0)).setTo(cv::GC_PR_FGD);
  } else {
    throw_error("grabcut_mask", "give a box or an initial mask");
  }
  for (const auto& p : in.foreground_strokes) cv::circle(gc, cv::Point(p[0], p[1]), in.stroke_radius, cv::GC_FGD, -1);
  for (const auto& p : in.background_strokes) cv::circle(gc, cv::Point(p[0], p[1]), in.stroke_radius, cv::GC_BGD, -1);
  int nfg = 0, nbg = 0;
  for (int y = 0; y < gc.rows; ++y)
    for (int x = 0; x < gc.cols; ++x) {
      int v = gc.at<uint8_t>(y, x);
      (v == cv::GC_FGD || v == cv::GC_PR_FGD ? nfg : nbg)++;
    }
  if (nfg == 0 || nbg == 0)
    throw_error("grabcut_mask", "need both foreground and background pixels (box covers the whole image?)");
  cv::Mat bgd, fgd;
  try {
    cv::grabCut(rgb, gc, cv::Rect(), bgd, fgd, std::max(1, in.iterations), cv::GC_INIT_WITH_MASK);
  } catch (const cv::Exception& e) {
    throw_error("grabcut_mask", e.what());
  }
  Mask m;
  m.width = image.width;
  m.height = image.height;
  m.data.resize(size_t(m.width) * m.height);
  for (int y = 0; y < gc.rows; ++y)
    for (int x = 0; x < gc.cols; ++x) {
      int v = gc.at<uint8_t>(y, x);
      m.at(x, y) = v == cv::GC_FGD || v == cv::GC_PR_FGD;
    }
  return m;
}

}  // namespace pd
