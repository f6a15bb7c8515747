// libtorch archive helpers (see torch_archive.h).
#include "core/io/torch_archive.h"

#include <cstring>
#include <filesystem>
#include <sstream>

#include "core/util/error.h"
#include "core/util/files.h"

namespace pd {

torch::Tensor string_tensor(const std::string& s) {
  torch::Tensor t = torch::empty({static_cast<int64_t>(s.size())}, torch::kUInt8);
  if (!s.empty()) std::memcpy(t.data_ptr<uint8_t>(), s.data(), s.size());
  return t;
}

std::string tensor_string(const torch::Tensor& t) {
  torch::Tensor c = t.contiguous();
  return std::string(reinterpret_cast<const char*>(c.data_ptr<uint8_t>()), static_cast<size_t>(c.numel()));
}

void save_archive_atomic(torch::serialize::OutputArchive& archive, const std::string& path) {
  std::ostringstream os;
  archive.save_to(os);
  write_file_atomic(path, os.str());
}

void load_archive(torch::serialize::InputArchive& archive, const std::string& path, const std::string& what) {
  if (!std::filesystem::exists(path)) throw_error(path, what + " file not found");
  try {
    std::istringstream is(read_file(path));
    archive.load_from(is);
  } catch (const pd::Error&) {
    throw;
  } catch (const std::exception& e) {
    throw_error(path, "not a PointDrape " + what + " (unreadable archive): " + e.what());
  }
}

}  // namespace pd
