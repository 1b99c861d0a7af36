#include "generator/vae.hpp"

#include "core/error.hpp"

namespace natlab::detail {
namespace nn = torch::nn;

VaeImpl::VaeImpl(const ModelConfig& config) : config_(config) {
  config_.validate();
  const auto& c = config_.channels;
  const int d = config_.dims;
  t8_ = config_.window / 8;
  auto down = [](int in, int out) {
    return nn::Conv1d(nn::Conv1dOptions(in, out, 4).stride(2).padding(1));
  };
  auto up = [](int in, int out) {
    return nn::ConvTranspose1d(nn::ConvTranspose1dOptions(in, out, 4).stride(2).padding(1));
  };
  auto smooth_up = [](int in, int out) {
    return nn::Conv1d(nn::Conv1dOptions(in, out, 3).padding(1));
  };
  const bool linear = config_.upsample == "linear";
  enc1_ = register_module("enc1", down(d, c[0]));
  enc_bn1_ = register_module("enc_bn1", nn::BatchNorm1d(c[0]));
  enc2_ = register_module("enc2", down(c[0], c[1]));
  enc_bn2_ = register_module("enc_bn2", nn::BatchNorm1d(c[1]));
  enc3_ = register_module("enc3", down(c[1], c[2]));
  enc_bn3_ = register_module("enc_bn3", nn::BatchNorm1d(c[2]));
  const int flat = t8_ * c[2];
  mu_ = register_module("mu", nn::Linear(flat, config_.latent));
  logvar_ = register_module("logvar", nn::Linear(flat, config_.latent));

  dec_fc_ = register_module("dec_fc", nn::Linear(config_.latent, flat));
  dec_bn0_ = register_module("dec_bn0", nn::BatchNorm1d(c[2]));
  if (linear)
    dec1c_ = register_module("dec1", smooth_up(c[2], c[1]));
  else
    dec1_ = register_module("dec1", up(c[2], c[1]));
  dec_bn1_ = register_module("dec_bn1", nn::BatchNorm1d(c[1]));
  if (linear)
    dec2c_ = register_module("dec2", smooth_up(c[1], c[0]));
  else
    dec2_ = register_module("dec2", up(c[1], c[0]));
  dec_bn2_ = register_module("dec_bn2", nn::BatchNorm1d(c[0]));
  if (linear)
    dec3c_ = register_module("dec3", smooth_up(c[0], config_.final_channels));
  else
    dec3_ = register_module("dec3", up(c[0], config_.final_channels));
  dec_bn3_ = register_module("dec_bn3", nn::BatchNorm1d(config_.final_channels));
  const int k = config_.final_kernel;
  out_ = register_module(
      "out", nn::Conv1d(nn::Conv1dOptions(config_.final_channels, d, k).padding(k / 2)));
}

std::pair<torch::Tensor, torch::Tensor> VaeImpl::encode(const torch::Tensor& x) {
  auto h = x.transpose(1, 2);  // N × D × T
  h = torch::relu(enc_bn1_(enc1_(h)));
  h = torch::relu(enc_bn2_(enc2_(h)));
  h = torch::relu(enc_bn3_(enc3_(h)));
  h = h.flatten(1);
  return {mu_(h), logvar_(h)};
}

torch::Tensor VaeImpl::decode(const torch::Tensor& z) {
  auto h = dec_fc_(z).view({z.size(0), config_.channels[2], t8_});
  h = torch::relu(dec_bn0_(h));
  h = torch::relu(dec_bn1_(up(1, h)));
  h = torch::relu(dec_bn2_(up(2, h)));
  h = torch::relu(dec_bn3_(up(3, h)));
  return out_(h).transpose(1, 2).contiguous();  // N × T × D
}

// Doubles the time axis: a transposed convolution (the thesis), or linear interpolation then a
// k3 convolution.
torch::Tensor VaeImpl::up(int layer, const torch::Tensor& h) {
  if (config_.upsample == "transposed") return (layer == 1 ? dec1_ : layer == 2 ? dec2_ : dec3_)(h);
  namespace F = torch::nn::functional;
  auto wide = F::interpolate(h, F::InterpolateFuncOptions()
                                    .size(std::vector<std::int64_t>{2 * h.size(2)})
                                    .mode(torch::kLinear)
                                    .align_corners(false));
  return (layer == 1 ? dec1c_ : layer == 2 ? dec2c_ : dec3c_)(wide);
}

VaeOutput VaeImpl::forward(const torch::Tensor& x, double noise_std, bool sample) {
  auto input = noise_std > 0 ? x + noise_std * torch::randn_like(x) : x;
  auto [mu, logvar] = encode(input);
  auto z = sample ? mu + torch::exp(0.5 * logvar) * torch::randn_like(mu) : mu;
  return {decode(z), mu, logvar};
}

std::vector<torch::Tensor> VaeImpl::penalised_weights() const {
  std::vector<torch::Tensor> out;
  const bool linear = config_.upsample == "linear";
  for (const auto& m :
       {enc1_->weight, enc2_->weight, enc3_->weight, mu_->weight, logvar_->weight, dec_fc_->weight,
        linear ? dec1c_->weight : dec1_->weight, linear ? dec2c_->weight : dec2_->weight,
        linear ? dec3c_->weight : dec3_->weight, out_->weight})
    out.push_back(m);
  return out;
}

LossTensors loss_terms(const torch::Tensor& x, const torch::Tensor& recon, const torch::Tensor& mu,
                       const torch::Tensor& logvar, double alpha, double velocity_weight) {
  const double n = static_cast<double>(x.size(0));
  auto rec = (recon - x).pow(2).sum() / n;
  auto kl = (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp())).sum() / n;
  auto total = rec + alpha * kl;
  torch::Tensor vel = torch::zeros({}, x.options());
  if (velocity_weight > 0) {  // x is N × T × D: differences along time
    vel = (recon.diff(1, 1) - x.diff(1, 1)).pow(2).sum() / n;
    total = total + velocity_weight * vel;
  }
  return {total, rec, kl, vel};
}

}  // namespace natlab::detail
