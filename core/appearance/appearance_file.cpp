// Appearance files and renderer priors (see appearance_file.h and docs/FORMATS.md
// "Appearance file"): the NeuralRenderer over the archive layer of appearance_archive.h.
#include "core/appearance/appearance_file.h"

#include "core/appearance/appearance_archive.h"
#include "core/util/error.h"

namespace pd {

void save_appearance(const Appearance& a, const std::string& path) {
  if (!a.renderer) throw_error(path, "appearance: no renderer to save");
  const int64_t p = a.body_descriptors.defined() && a.body_descriptors.dim() == 2 ? a.body_descriptors.size(1) : -1;
  if (p + 2 != a.renderer_config.in_channels)
    throw_error(path, "appearance: " + std::to_string(p) + " descriptor channels do not match the renderer's " +
                          std::to_string(a.renderer_config.in_channels) + " input channels (p + 2)");
  write_appearance_archive(a, *a.renderer, renderer_config_json(a.renderer_config), path);
}

Appearance load_appearance(const std::string& path, const std::string& body_path) {
  torch::serialize::InputArchive ar;
  nlohmann::json config;
  Appearance a = read_appearance_archive(path, body_path, ar, &config);
  a.renderer_config = renderer_config_from_json(config, path + ": meta.renderer");
  if (a.body_descriptors.size(1) + 2 != a.renderer_config.in_channels)
    throw_error(path + ": tensor 'body_descriptors'",
                std::to_string(a.body_descriptors.size(1)) + " descriptor channels do not match the renderer's " +
                    std::to_string(a.renderer_config.in_channels) + " input channels (p + 2)");
  a.renderer = NeuralRenderer(a.renderer_config);
  load_module_tensors(ar, "renderer.", *a.renderer, path);
  a.renderer->eval();
  return a;
}

void save_renderer(const NeuralRenderer& r, const RendererConfig& c, const nlohmann::json& training,
                   const std::string& path) {
  if (!r) throw_error(path, "renderer: nothing to save");
  write_renderer_archive(*r, renderer_config_json(c), training, path);
}

NeuralRenderer load_renderer(const std::string& path, RendererConfig* config) {
  torch::serialize::InputArchive ar;
  const RendererConfig c = renderer_config_from_json(read_renderer_archive(path, ar), path + ": meta.renderer");
  NeuralRenderer r(c);
  load_module_tensors(ar, "renderer.", *r, path);
  r->eval();
  if (config) *config = c;
  return r;
}

}  // namespace pd
