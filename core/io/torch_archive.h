// libtorch archives as PointDrape's model files use them (draping models, appearance
// files): text stored as uint8 tensors, atomic saving, loading with errors naming the file.
#pragma once
#include <exception>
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
// The zip container is checked first (core/io/npz.h check_zip: sizes, offsets and every
// record's CRC), so a bit flip or a truncated record is "<path>: entry '...': CRC mismatch".
void load_archive(torch::serialize::InputArchive& archive, const std::string& path, const std::string& what);

// The message of an exception from libtorch without its C++ backtrace (first line only).
std::string torch_error_text(const std::exception& e);
// pd::Error "<where>: contains NaN or infinite values" for a floating tensor that is not finite.
void check_finite_tensor(const torch::Tensor& t, const std::string& where);

}  // namespace pd
