// Retargeting a fitted session (see retarget.h).
#include "core/fit/retarget.h"

#include <algorithm>
#include <filesystem>

#include "core/body/body_model.h"
#include "core/fit/body_params_check.h"
#include "core/fit/outfit_drape.h"
#include "core/fit/soft_render.h"
#include "core/io/ply.h"
#include "core/util/error.h"

namespace fs = std::filesystem;

namespace pd {

std::vector<float> retarget_outfit(const FitSession& s, const BodyParams& params, const std::string& model_path) {
  if (s.code.empty()) throw_error("retarget", "the session has no fitted outfit code");
  Body body(s.body_path.empty() ? default_body_path() : s.body_path);
  std::string mp = model_path;
  if (mp.empty() && s.model_source.rfind("untrained:", 0) == 0) mp = s.model_source.substr(10);
  else if (mp.empty()) mp = s.model_source;
  OutfitModel model = load_outfit_model(mp, body.path());
  return drape_outfit(model, body, params, s.code);
}

void write_retarget(const FitSession& s, const BodyParams& params, const std::string& out, const std::string& model_path) {
  check_body_params(params, "retarget");
  std::vector<float> pts = retarget_outfit(s, params, model_path);
  std::string ext = fs::path(out).extension().string();
  if (ext == ".ply") {
    write_points_ply(out, pts);
  } else if (ext == ".png" || ext == ".jpg") {
    Body body(s.body_path.empty() ? default_body_path() : s.body_path);
    PosedBody posed = body.pose(params);
    std::vector<unsigned> faces = body.faces();
    SoftMesh mesh;
    mesh.vertices = &posed.vertices;
    mesh.faces = &faces;
    mesh.color = {0.75f, 0.75f, 0.78f};
    SoftPoints sp;
    sp.points = &pts;
    sp.radius_px = float(std::max(1.0, 1.2 * s.camera.width / 256.0));
    save_image(out, soft_render(s.camera, {mesh}, {sp}, nullptr, {40, 40, 48}).rgb);
  } else {
    throw_error(out, "output must end in .png, .jpg or .ply");
  }
}

}  // namespace pd
