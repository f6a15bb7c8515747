// The archive layer under appearance_file.h: appearance and renderer-prior files with the
// renderer as any torch::nn::Module (its parameters and buffers by name), so the format
// is independent of the renderer's construction. appearance_file.cpp is this plus
// building the NeuralRenderer from the stored config.
#pragma once
#include <string>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "core/appearance/appearance_file.h"

namespace pd {

constexpr const char* kAppearanceKind = "pointdrape-appearance";
constexpr const char* kRendererKind = "pointdrape-renderer";
constexpr int kAppearanceFileVersion = 1;

// Every parameter and buffer of `module` (recursive names, e.g. "down.0.conv.weight") as
// the archive tensor "<prefix><name>".
void save_module_tensors(torch::serialize::OutputArchive& archive, const std::string& prefix,
                         const torch::nn::Module& module);
// Copies "<prefix><name>" into each parameter and buffer of `module`. pd::Error naming
// `path` and the tensor when one is missing or has another shape or dtype.
void load_module_tensors(torch::serialize::InputArchive& archive, const std::string& prefix,
                         torch::nn::Module& module, const std::string& path);

// The renderer config as stored: RendererConfig::json (the file as read) with the struct's
// fields written over it, so a config changed in code is stored as used.
nlohmann::json renderer_config_json(const RendererConfig& config);

// Writes the appearance file (atomic); `a.renderer` and `a.renderer_config` are not read:
// the renderer is `renderer`, its config `renderer_config`. pd::Error for non-finite or
// inconsistent tensors (nothing is written then).
void write_appearance_archive(const Appearance& a, const torch::nn::Module& renderer,
                              const nlohmann::json& renderer_config, const std::string& path);
// Reads and checks everything but the renderer (left null, renderer_config default); the
// stored renderer config goes to `renderer_config`, and `archive` keeps the renderer's
// tensors for load_module_tensors(archive, "renderer.", ...). Errors as load_appearance.
Appearance read_appearance_archive(const std::string& path, const std::string& body_path,
                                   torch::serialize::InputArchive& archive, nlohmann::json* renderer_config);

void write_renderer_archive(const torch::nn::Module& renderer, const nlohmann::json& renderer_config,
                            const nlohmann::json& training, const std::string& path);
// Opens a renderer prior (or an appearance file: its renderer) and returns the stored
// renderer config; `archive` keeps the renderer's tensors ("renderer.<name>").
nlohmann::json read_renderer_archive(const std::string& path, torch::serialize::InputArchive& archive);

}  // namespace pd
