// Inputs the fuzzers (tests/fuzz) found mishandled by the garment loaders, each rebuilt here; the
// sanitizer build (POINTDRAPE_SANITIZE) is what turns the undefined-behaviour ones into failures.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>

#include "core/garment/cloth3d.h"
#include "core/util/files.h"
#include "tests/temp_dir.h"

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
