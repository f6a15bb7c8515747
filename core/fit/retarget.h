// Retargeting a fitted session: its outfit code draped on another pose or body shape.
#pragma once
#include <string>
#include <vector>

#include "core/fit/fit_pipeline.h"

namespace pd {

// Drape the session's outfit on `params` (pose/shape) -> N*3 world points.
std::vector<float> retarget_outfit(const FitSession& session, const BodyParams& params, const std::string& model_path = "");

// Retarget to a file: .ply (points) or .png (body + points through the session's crop camera).
void write_retarget(const FitSession& session, const BodyParams& params, const std::string& out,
                    const std::string& model_path = "");

}  // namespace pd
