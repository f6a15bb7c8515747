// Parametric garment templates: sampled parameters -> rest mesh placed around
// the T-posed (shaped) body. Two constructions, both closed-form:
//  * "pillow" panels for tops, t-shirts, bodices, trousers, shorts, jumpsuits:
//    a front and a back sheet over a warped (u,v) grid of the front view
//    (x right, y up), sewn together along the seams, each sheet lifted off
//    the body by the body's depth map plus ease, rounding to zero at the seams;
//  * rings for skirts and the skirt of dresses, gowns and coats: a cone/cylinder
//    hanging from the waist loop (or the bodice hem), radius max(flare line, body
//    envelope going down + ease), so it is a proper tube of cloth, not a body offset.
//    Gowns are dresses to the floor; coats have long sleeves, hang clear of trousers
//    beneath, and open ones are cut along the front centre from the hem to the neck.
// Parameter ranges live in assets/configs/garments.json ("classes"); the
// sampled values are stored with each outfit (docs/FORMATS.md).
#pragma once
#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/garment/dataset_io.h"
#include "core/garment/garment_mesh.h"

namespace pd {

// The body garments are built around (T-pose with the outfit's betas).
struct TemplateBody {
  std::vector<float> vertices;  // V*3
  std::vector<int32_t> faces;   // F*3
  std::vector<int> parts;       // V BodyPart labels
  std::vector<float> joints;    // 24*3
};

struct GarmentBuild {
  TriMesh mesh;                        // all pieces, one mesh
  std::vector<GarmentPiece> pieces;
  std::vector<int32_t> hem;            // skirt/dress hem loop
  std::vector<int32_t> attached;       // waistband vertices bound to the body
  std::vector<int32_t> shoulder;       // shoulder / sleeve-top seam vertices (bound where they lie on top of the body)
  std::vector<float> extra_thickness;  // per vertex (outer layers of layered outfits)
};

// The outfit classes make-garments draws from.
const std::vector<std::string>& outfit_classes();
// Whether an outfit class has a hem hanging free (a skirt, dress, gown or coat: GarmentBuild::hem).
bool outfit_has_hem(const std::string& outfit_class);

// Draws a class with the config's "class_weights".
std::string sample_outfit_class(const nlohmann::json& config, std::mt19937_64& rng);
// Draws parameters of an outfit class within config["classes"][class] ranges:
// {"pieces":[{"type":"skirt","style":"a-line","length":0.4,...}, ...], "target_vertices":N}.
nlohmann::json sample_outfit_params(const std::string& outfit_class, const nlohmann::json& config,
                                    std::mt19937_64& rng);
// Builds the rest mesh. Throws pd::Error for unknown piece types / bad parameters.
GarmentBuild build_outfit(const nlohmann::json& params, const TemplateBody& body);

// The default config (assets/configs/garments.json), parsed.
nlohmann::json load_garment_config(const std::string& path = {});

}  // namespace pd
