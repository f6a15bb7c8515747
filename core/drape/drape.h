// Torch-free facade of the draping network for ui/ and app/: plain arrays in,
// plain arrays out. World frame and units as in core/body/body_model.h.
#pragma once
#include <array>
#include <memory>
#include <string>
#include <vector>

namespace pd {

class Draper {
 public:
  Draper();
  ~Draper();
  Draper(Draper&&) noexcept;
  Draper& operator=(Draper&&) noexcept;

  // Loads a model (the shipped one when `model_path` is empty). When `body_path`
  // is given, the model must have been trained for that body (else pd::Error).
  void load(const std::string& model_path = "", const std::string& body_path = "");
  bool loaded() const;
  int code_dim() const;  // 8

  // Outfit points (N*3) for an outfit code (code_dim numbers; projected into the
  // unit ball) on a posed body: its drape points (N*3, pd::Body::drape_points)
  // and its global orientation (pose[0:3], axis-angle). Thread-safe.
  std::vector<float> drape(const std::vector<float>& code, const std::vector<float>& body_points,
                           const std::array<float, 3>& global_orient) const;

  // The GLO codes of the training outfits (for "random outfit" and presets).
  int num_training_codes() const;
  std::vector<float> training_code(int i) const;
  std::string training_class(int i) const;
  // All of them: num_training_codes() x code_dim numbers, row-major, and their classes.
  std::vector<float> training_codes() const;
  std::vector<std::string> training_classes() const;
  // A random training outfit's code (seeded), or a random code in the ball when the model has none.
  std::vector<float> random_code(unsigned long seed) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pd
