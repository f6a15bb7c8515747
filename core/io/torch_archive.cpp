// libtorch archive helpers (see torch_archive.h).
#include "core/io/torch_archive.h"

#include <cstring>
#include <filesystem>
#include <sstream>

#include <c10/util/Exception.h>

#include "core/io/npz.h"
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
  std::string bytes = read_file(path);  // pd::Error for a directory
  if (bytes.empty()) throw_error(path, "not a PointDrape " + what + " (the file is empty)");
  // A libtorch archive is a zip file: its structure and every record's CRC are checked
  // first, so a bit flip or a truncated record is named here rather than surfacing as a
  // raw libtorch message (or as wrong weights).
  check_zip(bytes, path, "a PointDrape " + what);
  try {
    std::istringstream is(std::move(bytes));
    archive.load_from(is);
  } catch (const pd::Error&) {
    throw;
  } catch (const std::exception& e) {
    throw_error(path, "not a PointDrape " + what + " (unreadable archive: " + torch_error_text(e) + ")");
  }
}

std::string torch_error_text(const std::exception& e) {
  const auto* c10e = dynamic_cast<const c10::Error*>(&e);
  std::string s = c10e ? c10e->what_without_backtrace() : e.what();
  // libtorch messages may carry a backtrace or a "Exception raised from ..." line: keep the first line.
  const size_t nl = s.find('\n');
  if (nl != std::string::npos) s.resize(nl);
  return s;
}

void check_finite_tensor(const torch::Tensor& t, const std::string& where) {
  if (!t.defined() || t.numel() == 0 || !t.is_floating_point()) return;
  if (!torch::isfinite(t.detach()).all().item<bool>())
    throw_error(where, "contains NaN or infinite values (corrupt weights)");
}

}  // namespace pd
