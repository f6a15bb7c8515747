// GLO training of the draping network (network + one code per outfit, Adam), with a
// validation Chamfer per epoch (codes of held-out outfits fitted by fit_code_3d).
// Data are in memory here (core/drape/drape_data.h). Warm start: warm_start.h;
// the held-out evaluation: core/eval/eval_drape.h.
#pragma once
#include <string>
#include <vector>

#include "core/drape/drape_data.h"
#include "core/drape/losses.h"
#include "core/drape/model_file.h"

namespace pd {

class JobContext;

struct DrapeTrainOptions {
  int epochs = 10;
  int batch = 4;
  int points = 2048;         // body/target points sampled per training sample (<= N)
  double lr = 1e-3;          // network
  double lr_codes = 1e-2;    // outfit codes
  double lr_decay = 1.0;     // per epoch
  double chamfer_weight = 1.0;
  double emd_weight = 0.0;   // weight of the auction EMD (metres) term
  double surface_weight = 0.0;  // weight of the thin-surface term (losses.h surface_squared; target normals from 16 neighbours)
  AuctionOptions emd;        // training auction settings
  double code_init_std = 0.1;
  uint64_t seed = 0;
  double max_minutes = 0;    // stop (and save) after this wall time when > 0
  int val_outfits = 8;       // validation: fit codes for up to this many held-out outfits
  int val_fit_steps = 30;
  std::string checkpoint;    // saved after every epoch when set; resumed from when it exists and `resume`
  bool resume = false;
  std::string command;       // recorded in the model's training summary
};

// Reads the "train" object of a drape config JSON into options (unknown keys are errors).
DrapeTrainOptions parse_train_options(const std::string& config_json, const std::string& where);

struct DrapeTrainLog {
  std::vector<double> train_loss;   // per epoch (mean over steps)
  std::vector<double> val_chamfer;  // per epoch, m^2 (NaN when no validation data)
  double seconds = 0;
  int64_t steps = 0;
};

// Trains model.net and model.codes (one code per train.outfit_ids) in place.
// Reports progress through ctx (may be null). Deterministic for a seed and thread count.
DrapeTrainLog train_drape(DrapeModel& model, const DrapeData& train, const DrapeData* val,
                          const DrapeTrainOptions& opt, JobContext* ctx = nullptr);

}  // namespace pd
