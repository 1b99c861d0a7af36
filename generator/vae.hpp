#pragma once
// Internal: the DGHMM network as a libtorch module. Includes torch, so only generator/*.cpp may
// include it; everything outside generator/ uses generator/model.hpp.
#include <torch/torch.h>

#include <optional>

#include "core/error.hpp"
#include "generator/latent_prior.hpp"
#include "generator/model.hpp"

namespace natlab::detail {

void init_threads();  // torch's thread count, once per process

// The value of `key` in a JSON object, as a T, or a natlab::Error naming the key.
template <class T>
T json_get(const nlohmann::json& j, const std::string& key, const char* type,
           const std::string& context) {
  if (!j.contains(key)) throw Error(context + ": '" + key + "' is missing");
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    throw Error(context + ": '" + key + "' must be " + type + ", got " +
                j.at(key).dump().substr(0, 60));
  }
}

template <class T>
T json_get_or(const nlohmann::json& j, const std::string& key, T fallback, const char* type,
              const std::string& context) {
  return j.contains(key) ? json_get<T>(j, key, type, context) : fallback;
}

struct VaeOutput {
  torch::Tensor recon, mu, logvar;
};

class VaeImpl : public torch::nn::Module {
 public:
  explicit VaeImpl(const ModelConfig& config);

  // x: N × T × D (time-major, as stored); returns mean and log-variance, N × latent each.
  std::pair<torch::Tensor, torch::Tensor> encode(const torch::Tensor& x);
  // z: N × latent → N × T × D.
  torch::Tensor decode(const torch::Tensor& z);
  // Training pass: noise on the input, reparameterised sample, decode. `noise_std` 0 disables
  // the input noise; `sample` false decodes the mean.
  VaeOutput forward(const torch::Tensor& x, double noise_std, bool sample);

  // Conv and dense weights (not biases or batch-norm scales): the L2 penalty applies to these.
  std::vector<torch::Tensor> penalised_weights() const;

  const ModelConfig& config() const { return config_; }

 private:
  ModelConfig config_;
  int t8_ = 30;
  torch::nn::Conv1d enc1_{nullptr}, enc2_{nullptr}, enc3_{nullptr};
  torch::nn::BatchNorm1d enc_bn1_{nullptr}, enc_bn2_{nullptr}, enc_bn3_{nullptr};
  torch::nn::Linear mu_{nullptr}, logvar_{nullptr};
  torch::nn::Linear dec_fc_{nullptr};
  torch::nn::BatchNorm1d dec_bn0_{nullptr}, dec_bn1_{nullptr}, dec_bn2_{nullptr}, dec_bn3_{nullptr};
  // One of the two up-sampling kinds is used (config.upsample); the other stays empty.
  torch::nn::ConvTranspose1d dec1_{nullptr}, dec2_{nullptr}, dec3_{nullptr};
  torch::nn::Conv1d dec1c_{nullptr}, dec2c_{nullptr}, dec3c_{nullptr};
  torch::Tensor up(int layer, const torch::Tensor& h);
  torch::nn::Conv1d out_{nullptr};
};
TORCH_MODULE(Vae);

// Loss terms per clip, averaged over the batch (see vae_loss in model.hpp).
struct LossTensors {
  torch::Tensor total, recon, kl, velocity;  // velocity: Σ over (T−1)×D of (Δx − Δx̂)², per clip
};
LossTensors loss_terms(const torch::Tensor& x, const torch::Tensor& recon, const torch::Tensor& mu,
                       const torch::Tensor& logvar, double alpha, double velocity_weight = 0.0);

}  // namespace natlab::detail

namespace natlab {

struct Model::Impl {
  ModelConfig config;
  detail::Vae net{nullptr};
  std::vector<float> mean, std;
  Skeleton skeleton = standard_skeleton();
  double fps = 60.0;
  nlohmann::json info = nlohmann::json::object();
  // The mixture prior fitted to these weights' posterior means (meta key "latent_prior").
  std::optional<LatentPrior> latent_prior;
  // Training state carried in the file (empty for a fresh model).
  std::unique_ptr<torch::optim::Adam> optimizer;
  torch::Tensor generator_state;  // CPU generator state at the save point (undefined if none)

  void make_optimizer(double learning_rate);
};

// Tensor ↔ vector helpers.
torch::Tensor to_tensor(const std::vector<float>& v, std::vector<std::int64_t> shape);
std::vector<float> to_vector(const torch::Tensor& t);
// Writes `impl` to `path` atomically.
void save_model_file(const Model::Impl& impl, const std::string& path,
                     bool with_training_state = true);

}  // namespace natlab
