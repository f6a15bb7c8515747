// Writes the seed corpora of the fuzzers whose files need the project's own writers (images and
// masks, a coarse body .npz, info.mat, a session and a capture folder, tiny model, appearance and
// renderer files), one folder per target under OUT_DIR; make_seeds.py writes the others.
// tests/fuzz/run_fuzzers.sh calls both. Nothing here is committed: the seeds are rebuilt.
//   fuzz_make_seeds OUT_DIR

#include <torch/torch.h>

#include <filesystem>
#include <iostream>

#include "core/appearance/appearance_file.h"
#include "core/appearance/renderer.h"
#include "core/body/body.h"
#include "core/body/body_model.h"
#include "core/body/make_body.h"
#include "core/drape/model_file.h"
#include "core/drape/network.h"
#include "core/fit/fit_pipeline.h"
#include "core/fit/fit_session.h"
#include "core/garment/cloth3d.h"
#include "core/io/image.h"
#include "core/io/keypoints.h"
#include "core/io/mask.h"
#include "core/util/files.h"
#include "tests/fuzz/fuzz_util.h"
#include "tests/mat5_compress.h"

namespace fs = std::filesystem;
using pd::ImageU8;

namespace {

fs::path g_out;

void seed(const std::string& target, const std::string& name, const std::string& bytes) {
  fs::create_directories(g_out / target);
  pd::write_file_atomic((g_out / target / name).string(), bytes);
}
std::string prefixed(uint8_t selector, const std::string& bytes) { return std::string(1, char(selector)) + bytes; }
std::string joined(const std::vector<std::string>& parts) {
  std::string s;
  for (size_t i = 0; i < parts.size(); ++i) s += (i ? pd_fuzz::kSeparator : "") + parts[i];
  return s;
}
std::string file_or_empty(const fs::path& p) { return fs::exists(p) ? pd::read_file(p.string()) : std::string(); }

ImageU8 gradient(int w, int h, int channels) {
  ImageU8 im;
  im.width = w, im.height = h, im.channels = channels;
  im.data.resize(size_t(w) * h * channels);
  for (size_t i = 0; i < im.data.size(); ++i) im.data[i] = uint8_t((i * 37) % 256);
  return im;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_make_seeds OUT_DIR\n";
    return 2;
  }
  g_out = argv[1];
  pd_fuzz::quiet();
  torch::set_num_threads(1);
  const fs::path tmp = pd_fuzz::scratch_dir();
  const std::string src = PD_SOURCE_DIR;
  auto tmp_bytes = [&](const std::string& name, const std::function<void(const std::string&)>& write) {
    const std::string p = (tmp / name).string();
    write(p);
    return pd::read_file(p);
  };

  {  // a coarse body model (a few hundred vertices) with every key a body file has
    pd::MakeBodyOptions o;
    o.voxel = 0.05;  // the coarsest make-body accepts
    o.shape_samples = 12;
    o.num_betas = 4;
    o.relax_iterations = 2;
    o.weight_smoothing = 4;
    seed("npz", "body_coarse.npz",
         tmp_bytes("body.npz", [&](const std::string& p) { pd::save_body_model(pd::make_default_body(o), p); }));
  }

  const std::string sample_kp = pd::read_file(src + "/assets/samples/sample_keypoints.json");

  // Images and masks: the sample photo downscaled (PNG, JPEG), grey / RGBA / label-map masks.
  const ImageU8 photo = pd::load_image(src + "/assets/samples/sample.png");
  const ImageU8 small = pd::resize_image(photo, 24, 32);
  seed("image", "photo.png", prefixed(0, tmp_bytes("p.png", [&](const std::string& p) { pd::save_image(p, small); })));
  seed("image", "photo.jpg", prefixed(1, tmp_bytes("p.jpg", [&](const std::string& p) { pd::save_image(p, small); })));
  seed("image", "rgba.png", prefixed(2, tmp_bytes("r.png", [&](const std::string& p) { pd::save_image(p, gradient(16, 16, 4)); })));
  ImageU8 labels = gradient(16, 16, 1);
  for (auto& v : labels.data) v = uint8_t(v % 20);
  seed("image", "labels.png", prefixed(2 | 8, tmp_bytes("l.png", [&](const std::string& p) { pd::save_image(p, labels); })));
  ImageU8 binary = gradient(16, 16, 1);
  for (auto& v : binary.data) v = v > 127 ? 255 : 0;
  seed("image", "mask.png", prefixed(4, tmp_bytes("m.png", [&](const std::string& p) { pd::save_image(p, binary); })));

  // info.mat (core/io/mat5.h), as written and with its variable in a zlib-compressed element (as
  // MATLAB writes by default).
  {
    pd::Cloth3dInfo info;
    info.num_frames = 2;
    info.poses.assign(2 * 72, 0.1f);
    info.shape.assign(10, 0.0f);
    info.trans.assign(2 * 3, 0.0f);
    info.garments = {"Top", "Trousers"};
    const std::string plain = tmp_bytes("info.mat", [&](const std::string& p) { pd::write_cloth3d_info(p, info); });
    seed("cloth3d_info", "info.mat", plain);
    seed("cloth3d_info", "info_z.mat", pd_test::compress_mat5_body(plain));
  }

  // A session folder (the files in fuzz_session's order).
  {
    pd::FitSession s;
    s.inputs.image = "/nowhere/photo.png";
    s.inputs.keypoints = "/nowhere/keypoints.json";
    s.image_source.path = s.inputs.image;
    s.keypoints_source.path = s.inputs.keypoints;
    s.image_width = 30, s.image_height = 40;
    s.crop.scale = 1.28, s.crop.dx = 1, s.crop.dy = -2, s.crop.size = 64;
    s.camera = pd::Camera::front_view(64, 64);
    s.camera_original = pd::Camera::front_view(30, 40);
    s.body_path = pd::default_body_path();
    s.code.assign(8, 0.1f);
    for (int i = 0; i < 12; ++i) s.points.push_back(0.01f * i);
    s.keypoints_crop.points[0] = {10, 10, 0.9f};
    s.overlay = gradient(8, 8, 3);
    const fs::path d = tmp / "session";
    pd::save_session(d.string(), s);
    seed("session", "session",
         joined({file_or_empty(d / "session.json"), file_or_empty(d / "keypoints.json"), file_or_empty(d / "outfit.ply"),
                 file_or_empty(d / "overlay.png")}));
  }

  // A capture folder of one frame (fuzz_capture's order).
  {
    nlohmann::json info = {{"version", 1}, {"kind", "pointdrape-capture"}, {"width", 16}, {"height", 16},
                           {"body_model", "default"}, {"seed", 0},
                           {"frames", {{{"name", "train/0000"}, {"split", "train"}}}}};
    auto png = [&](const ImageU8& im) { return tmp_bytes("f.png", [&](const std::string& p) { pd::save_image(p, im); }); };
    ImageU8 person = binary;
    seed("capture", "capture",
         joined({info.dump(1), "{}", png(gradient(16, 16, 3)), png(binary), png(person), sample_kp}));
  }

  // Model, appearance and renderer files: tiny networks through the real writers.
  {
    const pd::DrapeConfig cfg = pd::parse_drape_config(
        R"({"version": 1, "name": "tiny", "code_dim": 4, "style_mlp": [8], "width": 8, "output_hidden": 8,
            "block_types": {"A": [{"dim": 2, "grid": 8, "features": 4}, {"dim": 3, "grid": 4, "features": 4}]},
            "blocks": ["A"]})",
        "tiny drape config");
    pd::DrapeModel m = pd::make_drape_model(cfg, 2, 0.1, 0);
    m.outfit_ids = {"a", "b"};
    m.outfit_classes = {"dress", "shirt"};
    m.body_fingerprint = "0123456789abcdef";
    m.body_name = "body.npz";
    seed("model", "tiny.pt", tmp_bytes("m.pt", [&](const std::string& p) { pd::save_drape_model(m, p); }));
  }
  {
    const pd::RendererConfig rc = pd::renderer_config_from_json(
        {{"version", 1}, {"in_channels", 8}, {"filters", {4, 8}}, {"mask_channels", 2}}, "tiny renderer config");
    pd::Appearance a;
    a.renderer_config = rc;
    a.renderer = pd::NeuralRenderer(rc);
    a.point_descriptors = torch::randn({20, 6});
    a.body_descriptors = torch::randn({10, 6});
    a.code = {0.1f, -0.2f, 0.3f, 0.0f};
    a.betas.assign(10, 0.0f);
    a.body_fingerprint = "0123456789abcdef";
    a.body_name = "body.npz";
    a.drape_fingerprint = "0123456789abcdef";
    seed("appearance", "look.pt", prefixed(0, tmp_bytes("a.pt", [&](const std::string& p) { pd::save_appearance(a, p); })));
    seed("appearance", "prior.pt",
         prefixed(1, tmp_bytes("r.pt", [&](const std::string& p) { pd::save_renderer(a.renderer, rc, {{"captures", 1}}, p); })));
  }

  std::cout << "seeds written under " << g_out.string() << "\n";
  return 0;
}
