// Inputs the fuzzers (tests/fuzz) found mishandled by the garment loaders, each rebuilt here; the
// sanitizer build (POINTDRAPE_SANITIZE) is what turns the undefined-behaviour ones into failures.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>

#include "core/garment/cloth3d.h"
#include "core/util/files.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

// A .pc2 cache of 0 frames reads as an empty cache (it used to memcpy from a null pointer:
// undefined behaviour, reported by UBSan).
TEST(GarmentFuzzFindings, PointCacheOfZeroFramesReadsEmpty) {
  const TempDir tmp("pd_fuzz_findings_pc2");
  const std::string path = (tmp.dir / "empty.pc2").string();
  std::string b("POINTCACHE2\0", 12);
  const int32_t version = 1, points = 3, frames = 0;
  const float start = 0, rate = 1;
  for (const void* field : {static_cast<const void*>(&version), static_cast<const void*>(&points),
                            static_cast<const void*>(&start), static_cast<const void*>(&rate),
                            static_cast<const void*>(&frames)})
    b.append(static_cast<const char*>(field), 4);
  pd::write_file_atomic(path, b);
  const pd::PointCache c = pd::read_point_cache(path);
  EXPECT_EQ(c.num_points, 3);
  EXPECT_EQ(c.num_frames, 0);
  EXPECT_TRUE(c.xyz.empty());
}

// An info.mat whose first array declares 3 GB of dims in a 2 KB file is refused before matio reads
// it (matio allocated and cleared the declared dims first: over a second to fail).
TEST(GarmentFuzzFindings, InfoMatDeclaringHugeDimsIsRefusedBeforeMatioReadsIt) {
  if (!pd::have_matio()) GTEST_SKIP() << "built without libmatio";
  const TempDir tmp("pd_fuzz_findings_mat");
  const std::string path = (tmp.dir / "info.mat").string();
  pd::Cloth3dInfo info;
  info.num_frames = 2;
  info.poses.assign(2 * 72, 0.1f);
  info.shape.assign(10, 0.0f);
  info.trans.assign(2 * 3, 0.0f);
  info.garments = {"Top"};
  pd::write_cloth3d_info(path, info);
  EXPECT_EQ(pd::read_cloth3d_info(path).num_frames, 2);  // as written: fine
  std::string b = pd::read_file(path);
  // The first element is the struct (miMATRIX = 14); its second subelement is the dims (miINT32).
  uint32_t type;
  std::memcpy(&type, b.data() + 128, 4);
  ASSERT_EQ(type, 14u);
  const size_t dims_tag = 128 + 8 + 16;  // element tag, then the 16-byte array flags subelement
  uint32_t dims_type;
  std::memcpy(&dims_type, b.data() + dims_tag, 4);
  ASSERT_EQ(dims_type, 5u);  // miINT32
  const uint32_t huge = 3113851296u;
  std::memcpy(&b[dims_tag + 4], &huge, 4);
  pd::write_file_atomic(path, b);
  const std::string e = pd_test::error_of([&] { (void)pd::read_cloth3d_info(path); });
  EXPECT_NE(e.find(path + ": corrupt MATLAB .mat file (array at byte 128 declares a 3113851296-byte subelement"),
            std::string::npos)
      << e;
}
