// The neural render of a captured look on a body: the outfit points (draped by the
// network for the body's pose and shape) and the body mesh are rasterised with their
// descriptors (core/appearance/point_raster.h), the U-Net (renderer.h) decodes them into
// RGB and masks (person, cloth), and the RGB is composited over a background with the
// person mask. Shared by the capture trainer, eval-appearance, render-outfit and the GUI.
#pragma once
#include <array>
#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "core/appearance/appearance_file.h"
#include "core/body/body.h"
#include "core/geom/camera.h"
#include "core/io/image.h"
#include "core/io/mask.h"

namespace pd {

struct OutfitModel;

// What one view shows: the posed body and the outfit points in the world frame.
struct NeuralScene {
  std::vector<float> body_vertices;  // V*3 posed body
  std::vector<float> points;         // N*3 outfit points (empty: the body-only baseline)
};

// Renderer input of one view (1,C,H,W) (channels-last memory), differentiable in the
// appearance's descriptors.
torch::Tensor neural_input(const Appearance& appearance, const std::vector<unsigned>& body_faces,
                           const NeuralScene& scene, const Camera& camera);

// The renderer's output as images in [0,1]: rgb (B,3,H,W) and masks (B,M,H,W).
struct NeuralImages {
  torch::Tensor rgb, mask;
};
NeuralImages decode(const Appearance& appearance, const torch::Tensor& input);

// The pixel scale an appearance was captured at: pixels per metre at the body's depth in its
// training frames (appearance.capture "pixels_per_metre"; for a file without it, 80% of the
// training frame width over 1.7 m, a person filling its frame).
double captured_pixels_per_metre(const Appearance& appearance);
// The pixel scale `camera` sees the body of `scene` at (focal over the depth of its centroid).
double scene_pixels_per_metre(const NeuralScene& scene, const Camera& camera);
// decode(neural_input(...)) at `camera`, but never at a finer pixel scale than the capture's:
// the renderer learnt its descriptors' splats at that scale, and a finer one leaves gaps between
// the points that it fills with noise. Closer or larger views are rendered at the captured scale
// and resized (bilinear) to the camera's size.
NeuralImages render_at_captured_scale(const Appearance& appearance, const std::vector<unsigned>& body_faces,
                                      const NeuralScene& scene, const Camera& camera);

// rgb composited with the person mask (channel 0) over a background colour (RGB in [0,1]):
// (B,3,H,W).
torch::Tensor composite(const NeuralImages& images, const std::array<float, 3>& background);
// The same over a background image (B,3,H,W).
torch::Tensor composite(const NeuralImages& images, const torch::Tensor& background);

// (1,3,H,W) in [0,1] -> 8-bit RGB; (1,1,H,W) -> binary mask (> 0.5).
ImageU8 to_image(const torch::Tensor& rgb);
Mask to_mask(const torch::Tensor& mask);

// An appearance ready to render on any pose and shape: the file, the body model it was
// captured for and the draping model its points come from.
class AppearanceRenderer {
 public:
  // `drape_model` "": the shipped draping model. pd::Error when the appearance was captured
  // for another body or draping model.
  AppearanceRenderer(const std::string& appearance_path, const std::string& body_path = "",
                     const std::string& drape_model = "");
  ~AppearanceRenderer();
  const Appearance& appearance() const { return appearance_; }
  const Body& body() const;
  // The scene for body parameters (betas default to the captured body's when `own_betas` is false).
  NeuralScene scene(const BodyParams& params) const;
  struct Frame {
    ImageU8 rgb;  // composited over `background`
    Mask person, cloth;
  };
  Frame render(const BodyParams& params, const Camera& camera, const std::array<float, 3>& background = {1, 1, 1}) const;

 private:
  Appearance appearance_;
  std::unique_ptr<Body> body_;
  std::shared_ptr<OutfitModel> drape_;
};

}  // namespace pd
