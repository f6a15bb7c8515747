// Cloth segmentation masks: import (binary PNG, human-parsing label maps, the
// paper's RGBA samples), checks, and the GrabCut helper of the GUI mask tool.
// Torch-free; implemented in core/io/image_mask.cpp (needs OpenCV: library pd_image).
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/io/image.h"

namespace pd {

// Binary mask, rows top to bottom, 1 = cloth.
struct Mask {
  int width = 0, height = 0;
  std::vector<uint8_t> data;  // height*width, 0 or 1
  bool empty() const { return data.empty(); }
  uint8_t at(int x, int y) const { return data[size_t(y) * width + x]; }
  uint8_t& at(int x, int y) { return data[size_t(y) * width + x]; }
  size_t count() const;       // number of cloth pixels
  // {x0, y0, x1, y1} of the cloth pixels (x1, y1 exclusive); zeros when empty.
  std::array<int, 4> bbox() const;
};

// CIHP/LIP human-parsing label ids that are clothing (FACTS): upper clothes 5, dress 6,
// coat 7, pants 9, jumpsuits 10, skirt 12 (11 scarf optional).
inline const std::vector<int> kClothingLabelIds = {5, 6, 7, 9, 10, 12};

enum class MaskFormat {
  Auto,     // decided from the file: see load_cloth_mask
  Binary,   // grey/RGB: pixel > threshold (any channel) is cloth
  Labels,   // human-parsing label map (CIHP/LIP ids 0..19): id in `classes` is cloth
  RgbaAlphaMinusRed,  // the paper's samples: RGBA, cloth = alpha - red > threshold
};

struct MaskOptions {
  MaskFormat format = MaskFormat::Auto;
  std::vector<int> classes = kClothingLabelIds;  // label-map ids that are cloth
  int threshold = 127;
  bool allow_empty = false;  // an empty mask is an error unless set
};

MaskFormat parse_mask_format(const std::string& name);  // "auto", "binary", "labels", "rgba"
const char* mask_format_name(MaskFormat f);

// Reads a mask file. Auto: 4 channels whose alpha and colour both vary (the paper's
// samples) -> RgbaAlphaMinusRed; an opaque RGBA / grey+alpha file (alpha constant) is
// read as its colour part, a varying alpha over a constant colour as the alpha, a
// grey+alpha file as its grey where alpha > threshold. Then: one channel (or grey RGB)
// whose values are all in 0..19 and not only {0,1} -> Labels; a colour image whose
// colours are all PASCAL/LIP palette colours -> Labels (palette index = id); anything
// else -> Binary. 16-bit files with values in 0..255 keep their values (a 0/1 mask).
// `expected_width/height` (> 0) must match the file, else pd::Error stating both sizes.
// Empty masks, unreadable files: pd::Error; a mask covering every pixel: a warning.
Mask load_cloth_mask(const std::string& path, const MaskOptions& options = {}, int expected_width = 0,
                     int expected_height = 0);
// Converts an already loaded image (same rules; `where` names it in errors).
Mask mask_from_image(const ImageU8& image, const MaskOptions& options, const std::string& where);
// Same as load_cloth_mask for a label map given as ids.
Mask mask_from_labels(const ImageU8& labels, const std::vector<int>& classes);

void save_mask(const std::string& path, const Mask& mask);  // 0/255 grey PNG, atomic
ImageU8 mask_to_image(const Mask& mask);                     // 0/255 grey
// Nearest by default; `area`: the 0/255 image resized by area averaging (bilinear when
// enlarging) and thresholded at half: an output pixel is set when most of it was covered.
Mask resize_mask(const Mask& mask, int width, int height, bool area = false);
Mask crop_mask(const Mask& mask, const CropTransform& crop);  // nearest
// Intersection over union of two masks of the same size (1 when both are empty).
double mask_iou(const Mask& a, const Mask& b);
// Fraction of `pred`'s set pixels where `mask` is empty (0 when `pred` is empty): what an outfit's
// splatted points cover outside the cloth mask. Same sizes required (pd::Error otherwise).
double mask_outside_fraction(const Mask& pred, const Mask& mask);
// Colour overlay for previews: image tinted with `rgb` at `alpha` where mask is set.
ImageU8 overlay_mask(const ImageU8& image, const Mask& mask, std::array<uint8_t, 3> rgb = {255, 64, 64},
                     float alpha = 0.5f);

// GrabCut (OpenCV) from a box {x0, y0, x1, y1} (pixels; ignored when all zero and
// `init` is given) and optional strokes: fg/bg stroke pixels are (x, y) pairs painted
// with `stroke_radius`. `init` (same size as the image, optional) seeds probable
// foreground/background, so strokes can refine an existing mask.
struct GrabCutInput {
  std::array<int, 4> box{0, 0, 0, 0};
  std::vector<std::array<int, 2>> foreground_strokes, background_strokes;
  int stroke_radius = 4;
  int iterations = 5;
  const Mask* init = nullptr;
};
Mask grabcut_mask(const ImageU8& image, const GrabCutInput& input);

// The 256-entry PASCAL VOC / LIP colour palette (index -> RGB), as used by parsing tools.
std::array<uint8_t, 3> parsing_palette_color(int index);

}  // namespace pd
