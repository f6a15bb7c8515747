// A tiny generated garment data set for tests that need one on disk (make-garments' layout).
#pragma once
#include <cstdint>
#include <string>

#include "core/garment/generate.h"

// `outfits` outfits x `poses` poses of `split` from `seed`, one thread, written to `dir`; returns `dir`.
inline std::string make_tiny_garment_set(const std::string& dir, int outfits, int poses, uint64_t seed,
                                         const std::string& split = "train") {
  pd::MakeGarmentsOptions g;
  g.out = dir;
  g.outfits = outfits;
  g.poses = poses;
  g.seed = seed;
  g.split = split;
  g.threads = 1;
  pd::make_garments(g);
  return dir;
}
