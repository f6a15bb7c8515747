// Machine-readable summary of a body model file (`pointdrape body-info --json`)
// and the LBS speed benchmark (`pointdrape bench lbs`).
#pragma once
#include <nlohmann/json.hpp>

#include <string>

namespace pd {

// {"path", "vertices", "faces", "joints", "betas", "drape_points", "height_m",
//  "watertight", "posedirs", "landmarks"}: height_m is the rest-pose extent along
// +Y; watertight is computed (every edge in exactly two faces, opposite directions).
nlohmann::json body_info(const std::string& path);

// Median milliseconds per pose over `iterations` random poses and shapes
// (seeded): the plain C++ path of pd::Body::pose (vertices, joints and normals)
// and the differentiable torch lbs() at batch 1 without autograd.
nlohmann::json bench_lbs(const std::string& path, int iterations, uint64_t seed = 0);

}  // namespace pd
