// libtorch archives as PointDrape's model files use them (draping models, appearance
// files): text stored as uint8 tensors, atomic saving, loading with errors naming the file.
#pragma once
#include <string>

#include <torch/serialize/archive.h>
#include <torch/types.h>

namespace pd {

// Text <-> (n) uint8 tensor (the bytes of the string, e.g. JSON).
torch::Tensor string_tensor(const std::string& s);
std::string tensor_string(const torch::Tensor& t);

// Serialises `archive` and writes it to `path` atomically (core/util/files.h).
void save_archive_atomic(torch::serialize::OutputArchive& archive, const std::string& path);
// Reads the archive at `path` into `archive`. pd::Error naming the path: "<what> file not
// found" when missing, "not a PointDrape <what> (unreadable archive): ..." when it is not
// a libtorch archive (random bytes, a truncated file).
void load_archive(torch::serialize::InputArchive& archive, const std::string& path, const std::string& what);

}  // namespace pd
