// Draper facade (see drape.h).
#include "core/drape/drape.h"

#include <torch/torch.h>

#include <mutex>
#include <random>

#include "core/drape/model_file.h"
#include "core/util/error.h"

namespace pd {

struct Draper::Impl {
  DrapeModel model;
  std::string path;  // the model file, for messages
  bool loaded = false;
  mutable std::mutex mutex;
};

Draper::Draper() : impl_(std::make_unique<Impl>()) {}
Draper::~Draper() = default;
Draper::Draper(Draper&&) noexcept = default;
Draper& Draper::operator=(Draper&&) noexcept = default;

void Draper::load(const std::string& model_path, const std::string& body_path) {
  const std::string path = model_path.empty() ? default_drape_model_path() : model_path;
  DrapeModel m = load_drape_model(path, body_path);
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->model = std::move(m);
  impl_->path = path;
  impl_->loaded = true;
}

bool Draper::loaded() const { return impl_->loaded; }
int Draper::code_dim() const { return impl_->loaded ? impl_->model.config.code_dim : 8; }

std::vector<float> Draper::drape(const std::vector<float>& code, const std::vector<float>& body_points,
                                 const std::array<float, 3>& global_orient) const {
  if (!impl_->loaded) throw_error("Draper::drape", "no draping model loaded");
  const int d = impl_->model.config.code_dim;
  if (static_cast<int>(code.size()) != d)
    throw_error("Draper::drape", "code must have " + std::to_string(d) + " numbers, got " + std::to_string(code.size()));
  if (body_points.empty() || body_points.size() % 3 != 0)
    throw_error("Draper::drape", "body points must be a non-empty N*3 array");
  const int64_t N = static_cast<int64_t>(body_points.size() / 3);
  torch::NoGradGuard ng;
  torch::Tensor z = torch::from_blob(const_cast<float*>(code.data()), {1, d}, torch::kFloat32);
  torch::Tensor p = torch::from_blob(const_cast<float*>(body_points.data()), {1, N, 3}, torch::kFloat32);
  torch::Tensor o = torch::from_blob(const_cast<float*>(global_orient.data()), {1, 3}, torch::kFloat32);
  std::lock_guard<std::mutex> lock(impl_->mutex);
  torch::Tensor out = drape_world(impl_->model.net, p, o, z).contiguous();
  if (!torch::isfinite(out).all().item<bool>())
    throw_error(impl_->path, "the draping network's output is not finite (NaN/inf): corrupt weights, or non-finite "
                             "body points or code");
  return std::vector<float>(out.data_ptr<float>(), out.data_ptr<float>() + out.numel());
}

int Draper::num_training_codes() const {
  return impl_->loaded && impl_->model.codes.defined() ? static_cast<int>(impl_->model.codes.size(0)) : 0;
}

std::vector<float> Draper::training_code(int i) const {
  if (i < 0 || i >= num_training_codes())
    throw_error("Draper::training_code", "index " + std::to_string(i) + " out of range");
  torch::Tensor c = impl_->model.codes[i].contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

std::string Draper::training_class(int i) const {
  const auto& cls = impl_->model.outfit_classes;
  return i >= 0 && i < static_cast<int>(cls.size()) ? cls[i] : std::string();
}

std::vector<float> Draper::training_codes() const {
  if (num_training_codes() == 0) return {};
  const torch::Tensor c = impl_->model.codes.contiguous().to(torch::kFloat32);
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

std::vector<std::string> Draper::training_classes() const {
  std::vector<std::string> out(static_cast<size_t>(num_training_codes()));
  for (int i = 0; i < num_training_codes(); ++i) out[static_cast<size_t>(i)] = training_class(i);
  return out;
}

std::vector<float> Draper::random_code(unsigned long seed) const {
  std::mt19937_64 rng(seed);
  if (num_training_codes() > 0) {
    std::uniform_int_distribution<int> pick(0, num_training_codes() - 1);
    return training_code(pick(rng));
  }
  std::normal_distribution<float> n(0.0f, 0.5f);
  std::vector<float> z(code_dim());
  double s = 0;
  for (float& v : z) {
    v = n(rng);
    s += v * v;
  }
  if (s > 1.0)
    for (float& v : z) v /= static_cast<float>(std::sqrt(s));
  return z;
}

}  // namespace pd
