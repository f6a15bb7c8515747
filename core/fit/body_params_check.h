// Limits on body parameters that come from outside a fit (a command line, a session file, the
// GUI): every number finite, shape coefficients within kMaxAbsBeta standard deviations (the
// body's betas are unit-variance PCA coefficients), translations within kMaxAbsTransM metres.
// Beyond them the body's vertices overflow to NaN/inf or leave every view.
#pragma once
#include <string>

#include "core/body/body.h"

namespace pd {

constexpr float kMaxAbsBeta = 10.0f;
constexpr float kMaxAbsTransM = 1000.0f;
constexpr float kMaxAbsPoseRad = 100.0f;  // axis-angle components, radians

// pd::Error("<where>: betas[i]" / "pose[i]" / "trans[i]", what was expected) at the first bad value.
void check_body_params(const BodyParams& params, const std::string& where);
// The GUI's variant: non-finite values become 0, out-of-range ones the nearest limit. Returns a
// message naming what was changed ("" when nothing was).
std::string clamp_body_params(BodyParams& params);

}  // namespace pd
