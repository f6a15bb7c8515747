// Body model for the garment tests: the shipped default body when it exists,
// else a coarse one generated once and cached in the temp folder.
#pragma once
#include <filesystem>
#include <string>

#include "core/body/body_model.h"
#include "core/body/make_body.h"

namespace pd::test {

inline std::string garment_test_body() {
  const std::string shipped = default_body_path();
  if (std::filesystem::exists(shipped)) return shipped;
  const std::string cached = (std::filesystem::temp_directory_path() / "pd_garment_test_body.npz").string();
  if (!std::filesystem::exists(cached)) {
    MakeBodyOptions o;
    o.voxel = 0.02;
    o.shape_samples = 40;
    save_body_model(make_default_body(o), cached);
  }
  return cached;
}

}  // namespace pd::test
