// Plain C++ (no autograd) posing of a body model: the fast path behind
// pd::Body::pose. Same maths as lbs() in body_model.h, with sparse skinning
// weights and a sparse joint regressor.
#pragma once
#include <cstdint>
#include <vector>

#include "core/body/body.h"

namespace pd {

struct BodyModel;

struct PosingData {
  int V = 0, B = 0;                   // vertices, betas used (<= 10)
  std::vector<float> v_template;      // V*3
  std::vector<float> shapedirs;       // (V*3) x B, row-major
  std::vector<float> posedirs;        // (V*3) x 207, row-major; empty when the model has none
  std::vector<int> parents;           // 24
  // Joint regressor rows as (vertex, weight) lists.
  std::vector<std::vector<std::pair<int, float>>> jreg;
  // Skinning weights in CSR form: vertex v uses entries [w_start[v], w_start[v+1]).
  std::vector<int> w_start;
  std::vector<uint8_t> w_joint;
  std::vector<float> w_value;
};

PosingData make_posing_data(const BodyModel& model);

// vertices: V*3, joints: 24*3 (resized as needed).
void pose_fast(const PosingData& d, const BodyParams& params, std::vector<float>& vertices,
               std::vector<float>& joints);

// Area-weighted unit vertex normals of a triangle mesh (V*3 floats, F*3 indices).
void vertex_normals(const std::vector<float>& vertices, const std::vector<unsigned>& faces,
                    std::vector<float>& normals);

}  // namespace pd
