// Torch-free facade of the neural render (core/appearance/neural_render.h) for ui/ and app/,
// as pd::Draper is for the draping network: an appearance file loaded with its body and
// draping model, rendered on any pose, shape and camera into plain images. The outfit is
// re-draped only when the body parameters change (a camera move re-renders the kept scene).
#pragma once
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/body/body.h"
#include "core/geom/camera.h"
#include "core/io/image.h"

namespace pd {

class NeuralLook {
 public:
  NeuralLook();
  ~NeuralLook();
  NeuralLook(NeuralLook&&) noexcept;
  NeuralLook& operator=(NeuralLook&&) noexcept;

  // Loads an appearance file (capture-appearance) for a body model ("" = the bundled body)
  // and draping model ("" = the shipped one). pd::Error naming the file as AppearanceRenderer does.
  void load(const std::string& appearance_path, const std::string& body_path = "", const std::string& drape_model = "");
  bool loaded() const;
  const std::string& path() const;
  std::array<float, 10> betas() const;  // the captured body's shape
  bool has_points() const;              // false: a body-only (baseline) appearance
  int descriptor_channels() const;

  // One neural frame at the camera's size. rgb: the renderer's colour (not composited);
  // person / cloth: the mask heads as 8-bit alpha (1 channel; cloth empty when the renderer
  // has no cloth head). pd::Error on non-finite output.
  struct Frame {
    ImageU8 rgb, person, cloth;
    double drape_ms = 0;   // re-draping the outfit (0 when the body parameters were unchanged)
    double render_ms = 0;  // rasteriser + renderer
  };
  Frame render(const BodyParams& params, const Camera& camera) const;

  // The frame's two stages, for a caller that overlaps them (the live view drapes the next
  // pose while the last one renders). pose(): the body posed and the outfit re-draped (the
  // last result again for unchanged parameters); render(posed, camera): rasteriser and
  // renderer. Each stage is serialised on its own, so one thread may pose while another
  // renders; a Posed renders only through the look that made it (pd::Error otherwise).
  struct PosedScene;  // the posed body and the draped points (neural_look.cpp)
  struct Posed {
    std::shared_ptr<const PosedScene> scene;
    double drape_ms = 0;  // 0 when the last pose was reused
  };
  Posed pose(const BodyParams& params) const;
  Frame render(const Posed& posed, const Camera& camera) const;  // frame.drape_ms = posed.drape_ms

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Writes an appearance file made from the shipped renderer prior (assets/models/renderer_prior.pt)
// with seeded random descriptors and the draping model's first training outfit, on the bundled
// body: a look that renders at the real cost but has no captured colours (tests, benches).
void write_prior_appearance(const std::string& path, unsigned seed = 1);

// The frame over a background colour (RGB 0..255) with its person mask: what render-outfit writes.
ImageU8 composite_person(const NeuralLook::Frame& frame, const std::array<uint8_t, 3>& background);
// RGBA with the chosen mask as alpha (`cloth`: the outfit only, else the whole person) for
// drawing over another picture (the viewport's shaded body).
ImageU8 neural_rgba(const NeuralLook::Frame& frame, bool cloth);

}  // namespace pd
