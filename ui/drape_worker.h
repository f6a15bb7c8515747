// Live re-draping for the GUI: one background thread (pd::LatestWorker) owns the draping
// network (pd::Draper, torch-free facade) and drapes the latest request only. A request
// that arrives while another is running REPLACES the pending one (latest request
// wins; requests are never queued), so dragging a slider re-drapes as fast as the
// network allows and the shown cloud is never more than one drape behind.
// Results and the model's facts are published through pd::Snapshot; the UI
// thread polls them once per frame.
#pragma once
#include <array>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/drape/drape.h"
#include "core/util/job.h"
#include "core/util/latest_worker.h"

namespace pd::ui {

struct DrapeModelInfo {
  enum class Status { None, Loading, Ready, Failed };
  Status status = Status::None;
  std::string model_path;  // as requested ("" = the shipped model)
  std::string body_path;   // the body it was checked against
  std::string error;       // Failed: the pd::Error message (names the file)
  int code_dim = 8;
  std::vector<std::vector<float>> training_codes;  // GLO codes of the training outfits (may be empty)
  std::vector<std::string> training_classes;       // their garment classes ("" when unknown)
  std::vector<float> training_codes_flat;          // the same codes, row-major (K * code_dim)
  std::string codes_fingerprint;                   // outfit_codes_fingerprint of them ("" when none)
};

struct DrapeResult {
  unsigned long request_id = 0;  // the request it answers
  std::vector<float> points;     // N*3 world frame (empty on error)
  double ms = 0.0;               // wall time of the drape itself
  std::string error;             // non-empty: the drape threw
};

class DrapeWorker {
 public:
  DrapeWorker() = default;
  // Destruction stops and joins the thread (an unfinished drape completes first).
  DrapeWorker(const DrapeWorker&) = delete;
  DrapeWorker& operator=(const DrapeWorker&) = delete;

  // Loads a model on the worker thread (before any pending drape). `body_path`: the
  // body the model must have been trained for (pd::Draper::load checks it).
  void load_model(const std::string& model_path, const std::string& body_path);
  // Drapes `code` on a posed body (its drape points and global orientation). Replaces a
  // request still waiting; returns the new request's id (ids increase from 1).
  unsigned long request(std::vector<float> code, std::vector<float> body_points,
                        const std::array<float, 3>& global_orient);

  const Snapshot<DrapeResult>& results() const { return results_; }
  const Snapshot<DrapeModelInfo>& model_info() const { return model_info_; }
  // The loaded network (nullptr before a successful load); safe to use from any thread.
  std::shared_ptr<const Draper> draper() const;

  bool busy() const;                  // a load or drape is pending or running
  unsigned long completed() const;    // drapes finished (including failed ones)
  unsigned long superseded() const;   // requests replaced before they ran
  // Drapes finished during the last `window_s` seconds, divided by the window (drapes/s).
  double drapes_per_second(double window_s = 1.0) const;
  // Mean wall time between consecutive back-to-back drapes (the sustained rate while a slider
  // moves): 1000 / this = drapes/s; 0 when fewer than two back-to-back drapes happened.
  double sustained_ms() const;

 private:
  mutable std::mutex mutex_;  // guards draper_
  std::shared_ptr<const Draper> draper_;
  Snapshot<DrapeResult> results_;
  Snapshot<DrapeModelInfo> model_info_;
  LatestWorker worker_;  // last: its thread stops before the members above go
};

}  // namespace pd::ui
