// GLO training of the draping network (network + one code per outfit, Adam),
// 3D code fitting with the network frozen, and the held-out evaluation.
// Data are in memory here; core/drape/drape_data.h builds them from a garment
// dataset folder and the body model.
#pragma once
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/drape/losses.h"
#include "core/drape/model_file.h"

namespace pd {

class JobContext;

// S samples of K outfits, world frame, metres.
struct DrapeData {
  torch::Tensor body_points;    // (S,N,3) draping-network input (posed body drape points)
  torch::Tensor global_orient;  // (S,3) pose[0:3]
  torch::Tensor targets;        // (S,M,3) garment surface points
  torch::Tensor outfit;         // (S) int64 outfit index in [0,K)
  std::vector<std::string> outfit_ids, outfit_classes;  // K
  int64_t num_samples() const { return body_points.defined() ? body_points.size(0) : 0; }
  int64_t num_outfits() const { return static_cast<int64_t>(outfit_ids.size()); }
};

struct DrapeTrainOptions {
  int epochs = 10;
  int batch = 4;
  int points = 2048;         // body/target points sampled per training sample (<= N)
  double lr = 1e-3;          // network
  double lr_codes = 1e-2;    // outfit codes
  double lr_decay = 1.0;     // per epoch
  double chamfer_weight = 1.0;
  double emd_weight = 0.0;   // weight of the auction EMD (metres) term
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

// Warm start (`train-drape --init`): copies src's network into model (the same network config,
// or src's with blocks appended: DrapeNetImpl::grow_from with gain kGrowGain; else pd::Error
// naming `where` and both configs) and, for every outfit of model whose id is
// also one of src's with the same class, that outfit's code. A dataset extended with `make-garments --resume
// --outfits N` keeps its first outfits (and ids), so those keep their learned codes. With
// `train` (the data model.codes index), each other outfit starts from the code of the src outfit
// of its class (of any class when src has none) that drapes its first sample best (the starting
// point fit_code_3d would pick), else keeps its fresh code.
struct InitFromModel {
  int copied = 0;        // codes copied by outfit id
  int nearest = 0;       // codes set to the best-fitting src code
  int grown_blocks = 0;  // blocks model has beyond src's
};
// Scale of a grown network's new blocks at the start (see DrapeNetImpl::grow_from).
constexpr float kGrowGain = 0.1f;
InitFromModel init_from_model(DrapeModel& model, const DrapeModel& src, const std::string& where,
                              const DrapeData* train = nullptr, JobContext* ctx = nullptr);

struct CodeFitOptions {
  int steps = 100;
  int starts = 4;        // best training codes tried as starting points
  int points = 2048;     // points sampled per step
  double lr = 0.05;
  uint64_t seed = 0;
};
// Fits one code (d) to samples `rows` of `data` (same outfit), network frozen,
// with the Chamfer loss in 3D. Starts from the best of the model's training codes.
torch::Tensor fit_code_3d(DrapeModel& model, const DrapeData& data, const std::vector<int64_t>& rows,
                          const CodeFitOptions& opt);

struct DrapeEvalOptions {
  int fit_poses = 2;     // first poses of each outfit used to fit its code
  CodeFitOptions fit;
  bool emd = true;
  AuctionOptions emd_eval{0.002f, 300};
  int emd_points = 2048; // EMD on this many points sampled from each cloud (the auction is O(N^2) per round)
  int max_outfits = 0;   // 0 = all
};
// Held-out evaluation (see `pointdrape eval-drape`): JSON with chamfer_m2 (mean
// over samples of mean squared NN distance each way, summed over both
// directions, m^2) on the poses after the fitting poses, per_class chamfer, emd_m, samples,
// outfits, and fit_chamfer_m2 / per_class_fit_chamfer_m2: the same metric on the fitting poses
// themselves (what the network can drape at all; the gap to chamfer_m2 is the new poses' share).
std::string eval_drape(DrapeModel& model, const DrapeData& holdout, const DrapeEvalOptions& opt,
                       JobContext* ctx = nullptr);

// The metric's floor on a dataset folder: for the samples eval_drape measures (poses from
// `fit_poses` on, at most max_outfits outfits when > 0), the Chamfer (same convention) between
// the stored surface points and an independent area-uniform resampling of the same simulated
// surface with as many points. A prediction exactly on the true surface scores about this.
struct SamplingFloor {
  double chamfer_m2 = 0;
  std::map<std::string, double> per_class;  // mean per garment class
  int64_t samples = 0;
  int64_t skipped_other_mesh = 0;  // dataset_distance with same_sites: samples of another garment mesh
};
SamplingFloor sampling_floor(const std::string& dataset_dir, int fit_poses, int max_outfits = 0);

// Chamfer (same convention) between the stored points of matching samples (same outfit id and
// sample index, which must have the same class and pose) of two datasets, from sample
// `skip_poses` on. Two sets generated with the same seed but a different schedule (e.g.
// schedule.history) measure how much the drape of a pose depends on how it was reached.
// With `same_sites` the two drapes (of the same garment mesh; samples whose meshes differ are
// left out and counted in skipped_other_mesh) are compared at the same
// surface points (sample_surface_sites on a's drape, put on both) instead of the stored points:
// the stored points are area-sampled per drape, so a drape whose triangle areas change a little
// gets other sample sites, which adds up to about the sampling floor even where the surface is
// the same; this mode gives exactly 0 there.
SamplingFloor dataset_distance(const std::string& dir_a, const std::string& dir_b, int skip_poses,
                               int max_outfits = 0, bool same_sites = false);

}  // namespace pd
