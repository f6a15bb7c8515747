// Body files that are corrupt or degenerate: errors at load naming the file and the key,
// never a body that poses wrongly (an all-zero J_regressor) or a crash (an overflowing shape).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>

#include "core/body/body.h"
#include "core/body/body_model.h"
#include "core/io/npz.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "tests/test_util.h"

using pd_test::error_of;
#include "tests/temp_dir.h"

namespace fs = std::filesystem;

namespace {

const pd::NpzArchive& default_arrays() {
  static pd::NpzArchive a = pd::read_npz(pd::default_body_path());
  return a;
}

// The default body with one edit, written to dir/name; returns the load error ("" if it loads).
std::string load_variant(const std::string& dir, const std::string& name,
                         const std::function<void(pd::NpzArchive&)>& edit) {
  pd::NpzArchive a = default_arrays();
  edit(a);
  const std::string path = dir + "/" + name;
  pd::write_npz(path, a);
  return error_of([&] { pd::load_body_model(path); });
}

void set_float(pd::NpzArchive& a, const std::string& key, size_t i, float v) {
  std::vector<float> f = a[key].to_floats();
  f[i] = v;
  a[key] = pd::NpyArray::from_floats(f, a[key].shape);
}

}  // namespace

TEST(BodyRobust, DegenerateJRegressorIsAnErrorAtLoad) {
  const std::string dir = process_temp_dir("pd_body_robust_jreg");
  std::string e = load_variant(dir, "zero.npz", [](pd::NpzArchive& a) {
    std::vector<float> z(static_cast<size_t>(a["J_regressor"].numel()), 0.0f);
    a["J_regressor"] = pd::NpyArray::from_floats(z, a["J_regressor"].shape);
  });
  EXPECT_NE(e.find("zero.npz: key 'J_regressor'"), std::string::npos) << e;
  EXPECT_NE(e.find("sum to 1"), std::string::npos) << e;
  // One row doubled (joint 5 regressed twice as far from the origin).
  e = load_variant(dir, "double.npz", [](pd::NpzArchive& a) {
    std::vector<float> j = a["J_regressor"].to_floats();
    const int64_t V = a["J_regressor"].shape[1];
    for (int64_t v = 0; v < V; ++v) j[5 * V + v] *= 2;
    a["J_regressor"] = pd::NpyArray::from_floats(j, a["J_regressor"].shape);
  });
  EXPECT_NE(e.find("row 5"), std::string::npos) << e;
  // The shipped body passes.
  EXPECT_EQ(load_variant(dir, "same.npz", [](pd::NpzArchive&) {}), "");
}

TEST(BodyRobust, NanOrInfInBodyArraysAreErrors) {
  const std::string dir = process_temp_dir("pd_body_robust_nan");
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  for (const auto& [key, v] : std::vector<std::pair<std::string, float>>{
           {"v_template", nan}, {"shapedirs", inf}, {"weights", nan}, {"J_regressor", -inf}, {"posedirs", nan}}) {
    if (!default_arrays().count(key)) continue;
    std::string e = load_variant(dir, key + ".npz", [&, k = key, x = v](pd::NpzArchive& a) { set_float(a, k, 7, x); });
    EXPECT_NE(e.find("key '" + key + "'"), std::string::npos) << e;
    EXPECT_NE(e.find("NaN or infinite"), std::string::npos) << e;
  }
}

TEST(BodyRobust, OverflowingShapeAndGarbageFilesAreClearErrors) {
  const std::string dir = process_temp_dir("pd_body_robust_garbage");
  // v_template declaring (1537228672809129302, 3) in Fortran order (was a SIGSEGV in body-info).
  std::map<std::string, std::string> entries;
  for (const auto& [k, v] : default_arrays()) entries[k + ".npy"] = pd::serialize_npy(v);
  std::string npy = pd::serialize_npy(pd::NpyArray::from_floats({0, 0}, {2}));
  const std::string hdr = "'fortran_order': False, 'shape': (2,), }";
  const size_t at = npy.find(hdr);
  ASSERT_NE(at, std::string::npos);
  std::string fields = "'fortran_order': True, 'shape': (1537228672809129302, 3), }";
  std::string header = npy.substr(10, at - 10) + fields;
  header.append((64 - (10 + header.size() + 1) % 64) % 64, ' ');
  header += '\n';
  npy = npy.substr(0, 8) + std::string{static_cast<char>(header.size() & 0xff), static_cast<char>(header.size() >> 8)} +
        header + std::string(8, '\0');
  entries["v_template.npy"] = npy;
  pd::write_file_atomic(dir + "/overflow.npz", pd::serialize_zip(entries));
  std::string e = error_of([&] { pd::Body body(dir + "/overflow.npz"); });
  EXPECT_NE(e.find("overflow.npz"), std::string::npos) << e;
  EXPECT_NE(e.find("v_template"), std::string::npos) << e;
  EXPECT_NE(e.find("overflows"), std::string::npos) << e;
  // Garbage bytes: "not an .npz archive", naming the file.
  std::ofstream(dir + "/garbage.npz", std::ios::binary) << std::string(5000, 'x');
  e = error_of([&] { pd::load_body_model(dir + "/garbage.npz"); });
  EXPECT_NE(e.find("garbage.npz"), std::string::npos) << e;
  EXPECT_NE(e.find("not an .npz archive"), std::string::npos) << e;
  fs::create_directories(dir + "/folder.npz");
  EXPECT_NE(error_of([&] { pd::load_body_model(dir + "/folder.npz"); }).find("is a directory"), std::string::npos);
}

TEST(BodyRobust, PoseFileWithOutOfRangeNumbersIsAnError) {
  const std::string dir = process_temp_dir("pd_body_robust_pose");
  std::string pose = "[1e39";
  for (int i = 1; i < 72; ++i) pose += ", 0";
  std::ofstream(dir + "/p.json") << "{\"pose\": " << pose << "]}";
  std::string e = error_of([&] { pd::load_pose_file(dir + "/p.json"); });
  EXPECT_NE(e.find("p.json: pose"), std::string::npos) << e;
  EXPECT_NE(e.find("finite"), std::string::npos) << e;
}
