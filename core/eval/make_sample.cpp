#include "core/eval/make_sample.h"

#include <cmath>
#include <filesystem>
#include <random>

#include "core/body/body.h"
#include "core/body/body_model.h"
#include "core/fit/body_fit.h"
#include "core/geom/camera.h"
#include "core/fit/soft_render.h"
#include "core/garment/templates.h"
#include "core/io/image_io.h"
#include "core/io/keypoints.h"
#include "core/io/mask.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/log.h"

namespace pd {

namespace {

constexpr double kDeg = M_PI / 180.0;

void set_joint(BodyParams& p, int j, double x, double y, double z) {
  p.pose[3 * j] = float(x * kDeg);
  p.pose[3 * j + 1] = float(y * kDeg);
  p.pose[3 * j + 2] = float(z * kDeg);
}

}  // namespace

nlohmann::json make_sample(const std::string& dir, const SampleOptions& o) {
  std::mt19937_64 rng(o.seed);
  Body body(o.body_path.empty() ? default_body_path() : o.body_path);
  const BodyModel& bm = body.model();

  // Body: a relaxed standing pose, slightly turned, mild shape.
  BodyParams params;
  std::normal_distribution<double> g(0.0, 1.0);
  for (int i = 0; i < 3; ++i) params.betas[i] = float(0.5 * g(rng));
  set_joint(params, 0, 0, 12, 0);          // yaw towards the camera's left
  set_joint(params, 16, 0, -10, -62);      // l_shoulder down and a bit forward
  set_joint(params, 17, 0, 10, 58);        // r_shoulder
  set_joint(params, 18, 0, -25, 0);        // l_elbow bent
  set_joint(params, 19, 0, 12, 0);         // r_elbow
  set_joint(params, 1, -6, 0, 4);          // l_hip forward, out
  set_joint(params, 2, 4, 0, -5);          // r_hip
  set_joint(params, 4, 8, 0, 0);           // l_knee
  set_joint(params, 15, 4, -8, 0);         // head

  // Outfit rest mesh around the T-posed shaped body.
  BodyParams rest = params;
  rest.pose.fill(0.0f);
  PosedBody rest_body = body.pose(rest);
  TemplateBody tb;
  tb.vertices = rest_body.vertices;
  for (unsigned f : body.faces()) tb.faces.push_back(int32_t(f));
  tb.parts = body.parts();
  tb.joints = rest_body.joints;
  nlohmann::json gcfg = load_garment_config();
  std::mt19937_64 grng(o.seed * 7919 + 17);
  nlohmann::json gparams = sample_outfit_params(o.outfit_class, gcfg, grng);
  GarmentBuild garment = build_outfit(gparams, tb);
  const int Vg = garment.mesh.num_vertices();
  if (Vg == 0) throw_error("make-sample", "the garment template produced an empty mesh");

  // Skin the garment to the pose with the skinning weights of the nearest rest body vertex.
  torch::NoGradGuard ng;
  auto betas = torch::tensor(std::vector<float>(params.betas.begin(), params.betas.end())).view({1, -1});
  if (betas.size(1) > bm.num_betas()) betas = betas.slice(1, 0, bm.num_betas());
  auto pose = torch::tensor(std::vector<float>(params.pose.begin(), params.pose.end())).view({1, 72});
  auto out = lbs(bm, betas, pose, torch::zeros({1, 3}));
  auto gv = torch::from_blob(garment.mesh.vertices.data(), {Vg, 3}, torch::kFloat32).clone();
  auto bv = torch::from_blob(rest_body.vertices.data(), {body.num_vertices(), 3}, torch::kFloat32).clone();
  auto nn = torch::cdist(gv, bv).argmin(1);                            // (Vg)
  auto w = bm.weights.index_select(0, nn);                             // (Vg,24)
  auto T = torch::einsum("vj,jab->vab", {w, out.transforms[0]});      // (Vg,4,4)
  auto gh = torch::cat({gv, torch::ones({Vg, 1})}, 1).unsqueeze(2);    // (Vg,4,1)
  auto posed_g = T.bmm(gh).squeeze(2).slice(1, 0, 3).contiguous();
  std::vector<float> garment_posed(posed_g.data_ptr<float>(), posed_g.data_ptr<float>() + posed_g.numel());
  std::vector<unsigned> garment_faces(garment.mesh.faces.begin(), garment.mesh.faces.end());
  PosedBody posed = body.pose(params);
  std::vector<unsigned> body_faces = body.faces();
  // Garments are modelled a few mm off the body: push them out a little more along the
  // body normal so skinning does not let the body poke through.
  auto nb = torch::from_blob(posed.normals.data(), {body.num_vertices(), 3}, torch::kFloat32).index_select(0, nn);
  auto pushed = (posed_g + 0.006 * nb).contiguous();
  garment_posed.assign(pushed.data_ptr<float>(), pushed.data_ptr<float>() + pushed.numel());

  // Camera: long lens, looking at the body's front, framed on the body.
  Camera cam;
  cam.width = o.width;
  cam.height = o.height;
  cam.fx = cam.fy = o.focal;
  cam.cx = 0.5 * o.width;
  cam.cy = 0.5 * o.height;
  cam.R = {1, 0, 0, 0, -1, 0, 0, 0, -1};
  float ymin = 1e9f, ymax = -1e9f;
  for (size_t i = 1; i < posed.vertices.size(); i += 3) {
    ymin = std::min(ymin, posed.vertices[i]);
    ymax = std::max(ymax, posed.vertices[i]);
  }
  double ymid = 0.5 * (ymin + ymax);
  cam.t = {0.03, ymid, o.distance};  // camera y = -Y + t_y: the body centre at the image centre

  // Colours: striped fabric (stripes along the rest-pose height), skin, hair-less head.
  std::vector<float> gcol(3 * Vg);
  std::uniform_real_distribution<float> u01(0.f, 1.f);
  float hue = u01(rng);
  std::array<float, 3> c1{0.75f + 0.2f * hue, 0.22f, 0.28f + 0.3f * (1 - hue)}, c2{0.95f, 0.9f, 0.82f};
  for (int i = 0; i < Vg; ++i) {
    float y = garment.mesh.vertices[3 * i + 1];
    float s = 0.5f + 0.5f * std::sin(float(2 * M_PI) * y / 0.06f);
    float t = s > 0.7f ? 1.f : 0.f;
    for (int c = 0; c < 3; ++c) gcol[3 * i + c] = (1 - t) * c1[c] + t * c2[c];
  }
  SoftMesh bodym;
  bodym.vertices = &posed.vertices;
  bodym.faces = &body_faces;
  bodym.color = {0.86f, 0.68f, 0.56f};
  SoftMesh garm;
  garm.vertices = &garment_posed;
  garm.faces = &garment_faces;
  garm.colors = gcol;

  // Backdrop: vertical gradient, darker floor, noise.
  ImageU8 bg;
  bg.width = o.width;
  bg.height = o.height;
  bg.channels = 3;
  bg.data.resize(size_t(o.width) * o.height * 3);
  int floor_y = int(cam.project({0.0, double(ymin), 0.0})[1]) - 6;
  std::normal_distribution<float> px_noise(0.f, 3.f);
  for (int y = 0; y < o.height; ++y)
    for (int x = 0; x < o.width; ++x) {
      float t = float(y) / o.height;
      std::array<float, 3> c = y < floor_y ? std::array<float, 3>{150 + 60 * t, 170 + 40 * t, 190 + 20 * t}
                                           : std::array<float, 3>{120, 105, 90};
      for (int ch = 0; ch < 3; ++ch) bg.at(x, y, ch) = uint8_t(std::clamp(c[ch] + px_noise(rng), 0.f, 255.f));
    }
  SoftLight light;
  light.direction = {0.35f, 0.45f, 1.0f};
  SoftFrame fr = soft_render(cam, {bodym, garm}, {}, &bg, {0, 0, 0}, light);
  for (auto& v : fr.rgb.data) v = uint8_t(std::clamp(float(v) + px_noise(rng) * 0.7f, 0.f, 255.f));

  Mask mask;
  mask.width = o.width;
  mask.height = o.height;
  mask.data.resize(size_t(o.width) * o.height);
  for (size_t i = 0; i < mask.data.size(); ++i) mask.data[i] = fr.id[i] == 1;
  if (mask.count() == 0) throw_error("make-sample", "the garment is not visible in the sample image");

  // Keypoints: projected body keypoints + noise.
  auto proj = project_body_keypoints(body, params, cam);
  PersonKeypoints kp;
  kp.layout = KeypointLayout::Body25;
  std::normal_distribution<double> kn(0.0, o.keypoint_noise_px);
  for (int k = 0; k < kBody25Count; ++k) {
    if (!std::isfinite(proj[k][0])) continue;
    kp.points[k] = {float(proj[k][0] + kn(rng)), float(proj[k][1] + kn(rng)), float(0.85 + 0.1 * u01(rng))};
  }

  std::filesystem::create_directories(dir);
  save_image(dir + "/sample.png", fr.rgb);
  save_mask(dir + "/sample_mask.png", mask);
  write_openpose(dir + "/sample_keypoints.json", {kp});
  nlohmann::json truth;
  truth["comment"] = "Synthetic sample made by `pointdrape make-sample`; body params in the default body's frame.";
  truth["seed"] = o.seed;
  truth["outfit_class"] = o.outfit_class;
  truth["outfit_params"] = gparams;
  truth["body"] = {{"pose", params.pose}, {"betas", params.betas}, {"trans", params.trans}};
  truth["camera"] = camera_to_json(cam);
  truth["mask_pixels"] = mask.count();
  write_file_atomic(dir + "/sample_truth.json", truth.dump(1) + "\n");
  log_info("make-sample: wrote ", dir, "/sample.png (", o.width, "x", o.height, "), mask ", mask.count(), " px");
  return truth;
}

}  // namespace pd
