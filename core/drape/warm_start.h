// Warm start of a draping model (`train-drape --init`) from a trained one.
#pragma once
#include <cstdint>
#include <string>

#include "core/drape/drape_data.h"
#include "core/drape/model_file.h"

namespace pd {

class JobContext;

// Warm start (`train-drape --init`): copies src's network into model (the same network config,
// or src's with blocks appended: DrapeNetImpl::grow_from with gain kGrowGain; else pd::Error
// naming `where` and both configs) and, for every outfit of model whose id is
// also one of src's with the same class, that outfit's code. A dataset extended with `make-garments --resume
// --outfits N` keeps its first outfits (and ids), so those keep their learned codes. With
// `train` (the data model.codes index), each other outfit starts from the code of the src outfit
// of its class that drapes its first sample best (the starting point fit_code_3d would pick); when
// src has none of its class, the best of kInitAnyClassCandidates codes evenly spaced over src's
// (all when it has fewer); else it keeps its fresh code.
struct InitFromModel {
  int copied = 0;        // codes copied by outfit id
  int nearest = 0;       // codes set to the best-fitting src code
  int grown_blocks = 0;  // blocks model has beyond src's
};
// Source codes tried for a new outfit of a class src has none of (each is a forward pass of the
// network on the outfit's first sample).
constexpr int64_t kInitAnyClassCandidates = 128;
// Scale of a grown network's new blocks at the start (see DrapeNetImpl::grow_from).
constexpr float kGrowGain = 0.1f;
InitFromModel init_from_model(DrapeModel& model, const DrapeModel& src, const std::string& where,
                              const DrapeData* train = nullptr, JobContext* ctx = nullptr);

}  // namespace pd
