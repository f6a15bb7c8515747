// Draping-network data from a garment dataset folder: posed body drape points
// (core/body lbs + drape_points) paired with the garment surface points.
#pragma once
#include <string>

#include "core/drape/train.h"

namespace pd {

struct BodyModel;

// Loads every outfit of `dir` (at most max_outfits when > 0). Throws pd::Error
// when the folder is not a dataset or the data do not fit the body model.
DrapeData load_drape_data(const std::string& dir, const BodyModel& body, int max_outfits = 0);

}  // namespace pd
