// The model in memory: its config, the network, normalisation, encode/decode and latent draws.
// The file format is in model_file.cpp, evaluation and sampling rules in evaluation.cpp.
#include "generator/model.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <thread>

#include <ATen/CPUGeneratorImpl.h>

#include "core/error.hpp"
#include "generator/vae.hpp"

namespace natlab {

using detail::json_get;
using detail::json_get_or;

// ---------------------------------------------------------------- config

nlohmann::json ModelConfig::to_json() const {
  return {{"window", window},
          {"dims", dims},
          {"latent", latent},
          {"channels", channels},
          {"final_channels", final_channels},
          {"final_kernel", final_kernel},
          {"input_noise", input_noise},
          {"upsample", upsample},
          {"velocity_weight", velocity_weight}};
}

ModelConfig ModelConfig::from_json(const nlohmann::json& j) {
  const std::string context = "bad model config";
  if (!j.is_object())
    throw Error(context + ": expected an object, got " + std::string(j.type_name()));
  ModelConfig c;
  c.window = json_get<int>(j, "window", "an integer", context);
  c.dims = json_get<int>(j, "dims", "an integer", context);
  c.latent = json_get<int>(j, "latent", "an integer", context);
  c.channels = json_get<std::vector<int>>(j, "channels", "a list of integers", context);
  c.final_channels = json_get<int>(j, "final_channels", "an integer", context);
  c.final_kernel = json_get<int>(j, "final_kernel", "an integer", context);
  c.input_noise = json_get<double>(j, "input_noise", "a number", context);
  // Models written before these options existed are the thesis's network and loss.
  c.upsample = json_get_or<std::string>(j, "upsample", "transposed", "a string", context);
  c.velocity_weight = json_get_or<double>(j, "velocity_weight", 0.0, "a number", context);
  c.validate();
  return c;
}

void ModelConfig::validate() const {
  if (window <= 0 || window % 8 != 0 || window > 100'000)
    throw Error("model window must be a positive multiple of 8 (at most 100000), got " +
                std::to_string(window));
  if (dims <= 0 || dims > 10'000)
    throw Error("model dims must be 1 to 10000, got " + std::to_string(dims));
  if (latent <= 0 || latent > 10'000)
    throw Error("model latent size must be 1 to 10000, got " + std::to_string(latent));
  if (channels.size() != 3) throw Error("model needs 3 encoder channel widths");
  for (int c : channels)
    if (c <= 0 || c > 10'000)
      throw Error("model channel widths must be 1 to 10000, got " + std::to_string(c));
  if (final_channels <= 0 || final_channels > 10'000)
    throw Error("model final channel width must be 1 to 10000");
  if (final_kernel <= 0 || final_kernel % 2 == 0 || final_kernel > 999)
    throw Error("model final kernel must be odd (1 to 999)");
  // The dense layers hold (T/8 · channels[2]) × latent weights each: keep them within memory.
  if (static_cast<double>(window / 8) * channels[2] * latent > 2e8)
    throw Error("model is too large: (window/8 × channels[2]) × latent = " +
                std::to_string(static_cast<long long>(window / 8) * channels[2] * latent) +
                " weights per dense layer (at most 2e8)");
  if (!(input_noise >= 0) || !std::isfinite(input_noise))
    throw Error("model input noise must be >= 0");
  if (upsample != "transposed" && upsample != "linear")
    throw Error("model upsample must be \"transposed\" or \"linear\", got \"" + upsample + "\"");
  if (!(velocity_weight >= 0) || !std::isfinite(velocity_weight))
    throw Error("model velocity weight must be >= 0");
}

double AlphaSchedule::at(double epoch) const {
  if (epoch < warmup) return 0.0;
  if (ramp <= 0) return alpha_max;
  return alpha_max * std::min(1.0, (epoch - warmup) / ramp);
}

nlohmann::json Evaluation::to_json() const {
  nlohmann::json by_class = nlohmann::json::object();
  for (const auto& [name, e] : recon_mm_by_class)
    by_class[name] = {{"clips", e.clips}, {"recon_mm", e.recon_mm}};
  return {{"test_clips", test_clips},
          {"train_clips", train_clips},
          {"classes", classes},
          {"recon_mse", recon_mse},
          {"recon_mm", recon_mm},
          {"root_velocity_mse", root_velocity_mse},
          {"recon_mm_by_class", by_class},
          {"kl", kl},
          {"knn_k", knn_k},
          {"knn_accuracy", knn_accuracy},
          {"chance_majority", chance_majority},
          {"chance_uniform", chance_uniform},
          {"knn_accuracy_other_takes", knn_accuracy_other_takes},
          {"motion", motion},
          {"samples", samples}};
}

// ---------------------------------------------------------------- helpers

// Every command that runs the network uses all cores unless told otherwise (train --threads).
void detail::init_threads() {
  static std::once_flag once;
  std::call_once(once, [] {
    unsigned n = std::thread::hardware_concurrency();
    torch::set_num_threads(static_cast<int>(n ? n : 1));
  });
}

constexpr int kChunk = 256;

torch::Tensor to_tensor(const std::vector<float>& v, std::vector<std::int64_t> shape) {
  return torch::from_blob(const_cast<float*>(v.data()), shape, torch::kFloat32).clone();
}

std::vector<float> to_vector(const torch::Tensor& t) {
  auto c = t.contiguous().to(torch::kFloat32);
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

void set_model_threads(int threads) {
  detail::init_threads();
  if (threads > 0) torch::set_num_threads(threads);
}

void Model::Impl::make_optimizer(double learning_rate) {
  optimizer = std::make_unique<torch::optim::Adam>(net->parameters(),
                                                   torch::optim::AdamOptions(learning_rate));
}

// ---------------------------------------------------------------- Model

Model::Model() : Model(ModelConfig{}) {}

Model::Model(const ModelConfig& config, std::uint64_t seed) : impl_(std::make_unique<Impl>()) {
  detail::init_threads();
  config.validate();
  torch::manual_seed(seed);
  impl_->config = config;
  impl_->net = detail::Vae(config);
  impl_->mean.assign(static_cast<std::size_t>(config.dims), 0.0f);
  impl_->std.assign(static_cast<std::size_t>(config.dims), 1.0f);
}

Model::~Model() = default;
Model::Model(Model&&) noexcept = default;
Model& Model::operator=(Model&&) noexcept = default;

const ModelConfig& Model::config() const { return impl_->config; }
const std::vector<float>& Model::mean() const { return impl_->mean; }
const std::vector<float>& Model::std() const { return impl_->std; }
const Skeleton& Model::skeleton() const { return impl_->skeleton; }
double Model::fps() const { return impl_->fps; }
const nlohmann::json& Model::info() const { return impl_->info; }
const LatentPrior* Model::latent_prior() const {
  return impl_->latent_prior ? &*impl_->latent_prior : nullptr;
}
void Model::set_latent_prior(LatentPrior prior) {
  if (prior.dims != impl_->config.latent)
    throw Error("a latent prior of " + std::to_string(prior.dims) +
                " dimensions does not fit a model with latent size " +
                std::to_string(impl_->config.latent));
  impl_->latent_prior = std::move(prior);
}

std::int64_t Model::parameter_count() const {
  std::int64_t n = 0;
  for (const auto& p : impl_->net->parameters()) n += p.numel();
  return n;
}

void Model::set_normalisation(const Dataset& ds) {
  check_compatible(ds);
  impl_->mean = ds.mean;
  impl_->std = ds.std;
  impl_->skeleton = ds.skeleton;
  impl_->fps = ds.fps;
  impl_->info["dataset_fingerprint"] = ds.fingerprint();
  impl_->info["label_names"] = ds.label_names;
}

void Model::check_compatible(const Dataset& ds) const {
  const auto& c = impl_->config;
  if (ds.window != c.window)
    throw Error("model expects clips of " + std::to_string(c.window) + " frames, dataset has " +
                std::to_string(ds.window));
  if (ds.dims != c.dims)
    throw Error("model expects " + std::to_string(c.dims) + " channels per frame, dataset has " +
                std::to_string(ds.dims));
  const Skeleton& ms = impl_->skeleton;
  const Skeleton& dsk = ds.skeleton;
  if (dsk.names != ms.names || dsk.parents != ms.parents) {
    const std::string prefix = "model skeleton differs from the dataset's: ";
    if (ms.names.size() != dsk.names.size())
      throw Error(prefix + "the model has " + std::to_string(ms.names.size()) +
                  " joints, the dataset " + std::to_string(dsk.names.size()));
    auto sorted = [](std::vector<std::string> v) {
      std::sort(v.begin(), v.end());
      return v;
    };
    for (std::size_t j = 0; j < ms.names.size(); ++j) {
      if (ms.names[j] == dsk.names[j]) continue;
      if (sorted(ms.names) == sorted(dsk.names))
        throw Error(prefix + "the same joints in another order (joint " + std::to_string(j) +
                    " is '" + ms.names[j] + "' in the model, '" + dsk.names[j] +
                    "' in the dataset)");
      throw Error(prefix + "joint " + std::to_string(j) + " is '" + ms.names[j] +
                  "' in the model, '" + dsk.names[j] + "' in the dataset");
    }
    for (std::size_t j = 0; j < ms.parents.size() && j < dsk.parents.size(); ++j)
      if (ms.parents[j] != dsk.parents[j]) {
        auto name = [](const Skeleton& s, int i) {
          return i < 0          ? std::string("(none)")
                 : i < s.size() ? s.names[static_cast<std::size_t>(i)]
                                : std::to_string(i);
        };
        throw Error(prefix + "the parent of '" + ms.names[j] + "' is '" + name(ms, ms.parents[j]) +
                    "' in the model, '" + name(dsk, dsk.parents[j]) + "' in the dataset");
      }
    throw Error(prefix + "the model has " + std::to_string(ms.parents.size()) +
                " parents, the dataset " + std::to_string(dsk.parents.size()));
  }
  if (ds.mean.size() != static_cast<std::size_t>(c.dims) ||
      ds.std.size() != static_cast<std::size_t>(c.dims))
    throw Error("dataset has no normalisation statistics for " + std::to_string(c.dims) +
                " channels");
}

std::vector<float> Model::normalise(const float* clips, int n) const {
  const std::size_t d = impl_->mean.size();
  const std::size_t total =
      static_cast<std::size_t>(n) * static_cast<std::size_t>(impl_->config.window) * d;
  std::vector<float> out(total);
  for (std::size_t i = 0; i < total; ++i) {
    const float sd = impl_->std[i % d];
    out[i] = sd > 0 ? (clips[i] - impl_->mean[i % d]) / sd : 0.0f;  // std 0: a constant channel
  }
  return out;
}

std::vector<float> Model::unnormalise(const std::vector<float>& clips) const {
  const std::size_t d = impl_->mean.size();
  std::vector<float> out(clips.size());
  for (std::size_t i = 0; i < clips.size(); ++i)
    out[i] = clips[i] * impl_->std[i % d] + impl_->mean[i % d];
  return out;
}

void Model::encode(const std::vector<float>& clips, int n, std::vector<float>& mu,
                   std::vector<float>& logvar) const {
  const auto& c = impl_->config;
  if (clips.size() != static_cast<std::size_t>(n) * static_cast<std::size_t>(c.window * c.dims))
    throw Error("encode: expected " + std::to_string(n) + " × " + std::to_string(c.window) + " × " +
                std::to_string(c.dims) + " values, got " + std::to_string(clips.size()));
  torch::NoGradGuard no_grad;
  impl_->net->eval();
  auto x = to_tensor(clips, {n, c.window, c.dims});
  std::vector<torch::Tensor> mus, lvs;
  for (int i = 0; i < n; i += kChunk) {
    auto [m, l] = impl_->net->encode(x.slice(0, i, std::min(n, i + kChunk)));
    mus.push_back(m);
    lvs.push_back(l);
  }
  mu = n ? to_vector(torch::cat(mus)) : std::vector<float>{};
  logvar = n ? to_vector(torch::cat(lvs)) : std::vector<float>{};
}

std::vector<float> Model::decode(const std::vector<float>& latents, int n) const {
  const auto& c = impl_->config;
  if (latents.size() != static_cast<std::size_t>(n) * static_cast<std::size_t>(c.latent))
    throw Error("decode: expected " + std::to_string(n) + " × " + std::to_string(c.latent) +
                " latent values, got " + std::to_string(latents.size()));
  if (n == 0) return {};
  torch::NoGradGuard no_grad;
  impl_->net->eval();
  auto z = to_tensor(latents, {n, c.latent});
  std::vector<torch::Tensor> out;
  for (int i = 0; i < n; i += kChunk)
    out.push_back(impl_->net->decode(z.slice(0, i, std::min(n, i + kChunk))));
  return to_vector(torch::cat(out));
}

std::vector<float> Model::sample_latents(int n, std::uint64_t seed) const {
  if (n < 0) throw Error("sample: count must be >= 0");
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  return to_vector(torch::randn({n, impl_->config.latent}, gen));
}

}  // namespace natlab
