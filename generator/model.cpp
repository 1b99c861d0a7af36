#include "generator/model.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <unistd.h>

#include <ATen/CPUGeneratorImpl.h>
#include <caffe2/serialize/inline_container.h>

#include "core/error.hpp"
#include "core/output_file.hpp"
#include "core/npy.hpp"
#include "core/median.hpp"
#include "generator/vae.hpp"
#include "motion/naturalness_cues.hpp"

namespace natlab {

// ---------------------------------------------------------------- config

nlohmann::json ModelConfig::to_json() const {
  return {{"window", window},          {"dims", dims},
          {"latent", latent},          {"channels", channels},
          {"final_channels", final_channels}, {"final_kernel", final_kernel},
          {"input_noise", input_noise}, {"upsample", upsample},
          {"velocity_weight", velocity_weight}};
}

namespace {

// The value of `key` in a JSON object, as a T, or a natlab::Error naming the key.
template <class T>
T json_get(const nlohmann::json& j, const std::string& key, const char* type, const std::string& context) {
  if (!j.contains(key)) throw Error(context + ": '" + key + "' is missing");
  try {
    return j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    throw Error(context + ": '" + key + "' must be " + type + ", got " + j.at(key).dump().substr(0, 60));
  }
}

template <class T>
T json_get_or(const nlohmann::json& j, const std::string& key, T fallback, const char* type, const std::string& context) {
  return j.contains(key) ? json_get<T>(j, key, type, context) : fallback;
}

}  // namespace

ModelConfig ModelConfig::from_json(const nlohmann::json& j) {
  const std::string context = "bad model config";
  if (!j.is_object()) throw Error(context + ": expected an object, got " + std::string(j.type_name()));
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
    throw Error("model window must be a positive multiple of 8 (at most 100000), got " + std::to_string(window));
  if (dims <= 0 || dims > 10'000) throw Error("model dims must be 1 to 10000, got " + std::to_string(dims));
  if (latent <= 0 || latent > 10'000) throw Error("model latent size must be 1 to 10000, got " + std::to_string(latent));
  if (channels.size() != 3) throw Error("model needs 3 encoder channel widths");
  for (int c : channels)
    if (c <= 0 || c > 10'000) throw Error("model channel widths must be 1 to 10000, got " + std::to_string(c));
  if (final_channels <= 0 || final_channels > 10'000) throw Error("model final channel width must be 1 to 10000");
  if (final_kernel <= 0 || final_kernel % 2 == 0 || final_kernel > 999) throw Error("model final kernel must be odd (1 to 999)");
  // The dense layers hold (T/8 · channels[2]) × latent weights each: keep them within memory.
  if (static_cast<double>(window / 8) * channels[2] * latent > 2e8)
    throw Error("model is too large: (window/8 × channels[2]) × latent = " +
                std::to_string(static_cast<long long>(window / 8) * channels[2] * latent) + " weights per dense layer (at most 2e8)");
  if (!(input_noise >= 0) || !std::isfinite(input_noise)) throw Error("model input noise must be >= 0");
  if (upsample != "transposed" && upsample != "linear")
    throw Error("model upsample must be \"transposed\" or \"linear\", got \"" + upsample + "\"");
  if (!(velocity_weight >= 0) || !std::isfinite(velocity_weight)) throw Error("model velocity weight must be >= 0");
}

double AlphaSchedule::at(double epoch) const {
  if (epoch < warmup) return 0.0;
  if (ramp <= 0) return alpha_max;
  return alpha_max * std::min(1.0, (epoch - warmup) / ramp);
}

nlohmann::json Evaluation::to_json() const {
  nlohmann::json by_class = nlohmann::json::object();
  for (const auto& [name, e] : recon_mm_by_class) by_class[name] = {{"clips", e.clips}, {"recon_mm", e.recon_mm}};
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
          {"motion", motion}};
}

// ---------------------------------------------------------------- helpers

namespace {
void init_threads() {
  static std::once_flag once;
  std::call_once(once, [] {
    unsigned n = std::thread::hardware_concurrency();
    torch::set_num_threads(static_cast<int>(n ? n : 1));
  });
}

constexpr int kChunk = 256;
}  // namespace

torch::Tensor to_tensor(const std::vector<float>& v, std::vector<std::int64_t> shape) {
  return torch::from_blob(const_cast<float*>(v.data()), shape, torch::kFloat32).clone();
}

std::vector<float> to_vector(const torch::Tensor& t) {
  auto c = t.contiguous().to(torch::kFloat32);
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

void Model::Impl::make_optimizer(double learning_rate) {
  optimizer = std::make_unique<torch::optim::Adam>(net->parameters(), torch::optim::AdamOptions(learning_rate));
}

// ---------------------------------------------------------------- Model

Model::Model() : Model(ModelConfig{}) {}

Model::Model(const ModelConfig& config, std::uint64_t seed) : impl_(std::make_unique<Impl>()) {
  init_threads();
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
      throw Error(prefix + "the model has " + std::to_string(ms.names.size()) + " joints, the dataset " +
                  std::to_string(dsk.names.size()));
    auto sorted = [](std::vector<std::string> v) {
      std::sort(v.begin(), v.end());
      return v;
    };
    for (std::size_t j = 0; j < ms.names.size(); ++j) {
      if (ms.names[j] == dsk.names[j]) continue;
      if (sorted(ms.names) == sorted(dsk.names))
        throw Error(prefix + "the same joints in another order (joint " + std::to_string(j) + " is '" + ms.names[j] +
                    "' in the model, '" + dsk.names[j] + "' in the dataset)");
      throw Error(prefix + "joint " + std::to_string(j) + " is '" + ms.names[j] + "' in the model, '" + dsk.names[j] +
                  "' in the dataset");
    }
    for (std::size_t j = 0; j < ms.parents.size() && j < dsk.parents.size(); ++j)
      if (ms.parents[j] != dsk.parents[j]) {
        auto name = [](const Skeleton& s, int i) { return i < 0 ? std::string("(none)") : i < s.size() ? s.names[static_cast<std::size_t>(i)] : std::to_string(i); };
        throw Error(prefix + "the parent of '" + ms.names[j] + "' is '" + name(ms, ms.parents[j]) + "' in the model, '" +
                    name(dsk, dsk.parents[j]) + "' in the dataset");
      }
    throw Error(prefix + "the model has " + std::to_string(ms.parents.size()) + " parents, the dataset " +
                std::to_string(dsk.parents.size()));
  }
  if (ds.mean.size() != static_cast<std::size_t>(c.dims) || ds.std.size() != static_cast<std::size_t>(c.dims))
    throw Error("dataset has no normalisation statistics for " + std::to_string(c.dims) + " channels");
}

std::vector<float> Model::normalise(const float* clips, int n) const {
  const std::size_t d = impl_->mean.size();
  const std::size_t total = static_cast<std::size_t>(n) * static_cast<std::size_t>(impl_->config.window) * d;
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
  for (std::size_t i = 0; i < clips.size(); ++i) out[i] = clips[i] * impl_->std[i % d] + impl_->mean[i % d];
  return out;
}

void Model::encode(const std::vector<float>& clips, int n, std::vector<float>& mu, std::vector<float>& logvar) const {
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
    throw Error("decode: expected " + std::to_string(n) + " × " + std::to_string(c.latent) + " latent values, got " +
                std::to_string(latents.size()));
  if (n == 0) return {};
  torch::NoGradGuard no_grad;
  impl_->net->eval();
  auto z = to_tensor(latents, {n, c.latent});
  std::vector<torch::Tensor> out;
  for (int i = 0; i < n; i += kChunk) out.push_back(impl_->net->decode(z.slice(0, i, std::min(n, i + kChunk))));
  return to_vector(torch::cat(out));
}

std::vector<float> Model::sample_latents(int n, std::uint64_t seed) const {
  if (n < 0) throw Error("sample: count must be >= 0");
  auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
  return to_vector(torch::randn({n, impl_->config.latent}, gen));
}

// ---------------------------------------------------------------- files

void save_model_file(const Model::Impl& impl, const std::string& path, bool with_training_state) {
  nlohmann::json meta;
  meta["format"] = kModelFormat;
  meta["version"] = kModelVersion;
  meta["config"] = impl.config.to_json();
  meta["mean"] = impl.mean;
  meta["std"] = impl.std;
  meta["skeleton"] = {{"names", impl.skeleton.names}, {"parents", impl.skeleton.parents}};
  meta["fps"] = impl.fps;
  meta["info"] = impl.info;

  torch::serialize::OutputArchive archive;
  archive.write("meta", c10::IValue(meta.dump()));
  torch::serialize::OutputArchive weights;
  impl.net->save(weights);
  archive.write("model", weights);
  if (impl.optimizer && with_training_state) {
    torch::serialize::OutputArchive opt;
    impl.optimizer->save(opt);
    archive.write("optimizer", opt);
  }
  if (impl.generator_state.defined() && with_training_state) archive.write("rng", impl.generator_state, /*is_buffer=*/true);

  namespace fs = std::filesystem;
  fs::path target(path);
  if (target.has_parent_path() && !fs::is_directory(target.parent_path()))
    throw Error("cannot write model '" + path + "': no directory " + target.parent_path().string());
  std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  try {
    archive.save_to(tmp);
  } catch (const c10::Error& e) {
    throw Error("cannot write model '" + path + "': " + e.what_without_backtrace());
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error("cannot write model '" + path + "': " + ec.message());
  }
}

void Model::save(const std::string& path, bool with_training_state) const {
  save_model_file(*impl_, path, with_training_state);
}

namespace {

// Caffe2's zip reader over a file already in memory.
class MemoryReader : public caffe2::serialize::ReadAdapterInterface {
 public:
  explicit MemoryReader(const std::vector<std::uint8_t>& bytes) : bytes_(bytes) {}
  size_t size() const override { return bytes_.size(); }
  size_t read(uint64_t pos, void* buf, size_t n, const char* /*what*/) const override {
    if (pos >= bytes_.size()) return 0;
    n = std::min<size_t>(n, bytes_.size() - static_cast<size_t>(pos));
    std::memcpy(buf, bytes_.data() + pos, n);
    return n;
  }

 private:
  const std::vector<std::uint8_t>& bytes_;
};

std::string shape_string(c10::IntArrayRef sizes) {
  std::string out = "[";
  for (std::size_t k = 0; k < sizes.size(); ++k) out += (k ? ", " : "") + std::to_string(sizes[k]);
  return out + "]";
}

struct StoredTensor {
  std::string name;  // e.g. model/mu/weight
  torch::Tensor tensor;
};

// Every tensor of an archive and of its nested archives.
void collect_tensors(torch::serialize::InputArchive& archive, const std::string& prefix, std::vector<StoredTensor>& out,
                     int depth) {
  if (depth > 32) throw Error("archives nested too deep");
  for (const auto& key : archive.keys()) {
    torch::Tensor t;
    if (archive.try_read(key, t)) {
      out.push_back({prefix + key, t});
      continue;
    }
    torch::serialize::InputArchive nested;
    if (archive.try_read(key, nested)) collect_tensors(nested, prefix + key + "/", out, depth + 1);
  }
}

// Checks what the torch loader does not: that every tensor lies inside its storage, that every
// storage is backed by as many bytes of the file as it claims (a shortened record would be read
// past its end), and that every floating-point value is finite.
void check_stored_tensors(torch::serialize::InputArchive& archive, const std::vector<std::uint8_t>& bytes,
                          const std::string& path) {
  std::vector<StoredTensor> tensors;
  collect_tensors(archive, "", tensors, 0);
  std::vector<std::size_t> storage_bytes;
  std::set<const void*> seen;
  for (const auto& [name, t] : tensors) {
    if (!t.device().is_cpu()) throw Error("model '" + path + "': tensor '" + name + "' is not a CPU tensor");
    if (t.numel() > 0) {
      std::int64_t last = t.storage_offset();
      if (last < 0) throw Error("model '" + path + "': corrupt file: tensor '" + name + "' has a negative storage offset");
      for (std::int64_t k = 0; k < t.dim(); ++k) {
        if (t.stride(k) < 0) throw Error("model '" + path + "': corrupt file: tensor '" + name + "' has a negative stride");
        last += (t.size(k) - 1) * t.stride(k);
      }
      const auto needed = static_cast<std::size_t>(last + 1) * t.element_size();
      if (needed > t.storage().nbytes())
        throw Error("model '" + path + "': corrupt file: tensor '" + name + "' of shape " + shape_string(t.sizes()) +
                    " needs " + std::to_string(needed) + " bytes, its storage holds " + std::to_string(t.storage().nbytes()));
    }
    if (t.storage() && seen.insert(t.storage().unsafeGetStorageImpl()).second) storage_bytes.push_back(t.storage().nbytes());
  }
  // Each storage claims a record (data/N) of the file of at least its size.
  std::vector<std::pair<std::size_t, std::string>> records;  // size, name
  caffe2::serialize::PyTorchStreamReader reader(std::make_shared<MemoryReader>(bytes));
  for (const auto& record : reader.getAllRecords())
    if (record.rfind("data/", 0) == 0) records.emplace_back(std::get<1>(reader.getRecord(record)), record);
  std::sort(storage_bytes.rbegin(), storage_bytes.rend());
  std::sort(records.rbegin(), records.rend());
  if (storage_bytes.size() > records.size())
    throw Error("model '" + path + "': corrupt file: " + std::to_string(storage_bytes.size()) + " tensor storages but " +
                std::to_string(records.size()) + " data records");
  for (std::size_t i = 0; i < storage_bytes.size(); ++i)
    if (storage_bytes[i] > records[i].first) {
      // Name a record that no storage matches exactly: the shortened one.
      std::multiset<std::size_t> sizes(storage_bytes.begin(), storage_bytes.end());
      std::string odd;
      for (auto it = records.rbegin(); it != records.rend() && odd.empty(); ++it) {
        auto match = sizes.find(it->first);
        if (match != sizes.end()) sizes.erase(match);
        else odd = " (record " + it->second + " holds " + std::to_string(it->first) + " bytes)";
      }
      throw Error("model '" + path + "': corrupt file: a tensor storage of " + std::to_string(storage_bytes[i]) +
                  " bytes has fewer bytes of data in the file" + odd + ": a truncated record");
    }
  for (const auto& [name, t] : tensors) {
    if (!t.is_floating_point() || t.numel() == 0) continue;
    auto flat = t.reshape(-1);
    auto bad = (~torch::isfinite(flat)).nonzero();
    if (bad.size(0) == 0) continue;
    const std::int64_t i = bad[0][0].item<std::int64_t>();
    char value[32];
    std::snprintf(value, sizeof value, "%g", flat[i].item<double>());
    throw Error("model '" + path + "': tensor '" + name + "' holds the non-finite value " + value + " at " +
                npy::index_string(std::vector<std::int64_t>(t.sizes().begin(), t.sizes().end()), i));
  }
}

struct ExpectedTensor {
  std::vector<std::int64_t> shape;
  caffe2::TypeMeta dtype;
};

std::map<std::string, ExpectedTensor> tensor_shapes(const torch::nn::Module& net) {
  std::map<std::string, ExpectedTensor> out;
  for (const auto& p : net.named_parameters()) out[p.key()] = {p.value().sizes().vec(), p.value().dtype()};
  for (const auto& b : net.named_buffers()) out[b.key()] = {b.value().sizes().vec(), b.value().dtype()};
  return out;
}

std::string config_summary(const ModelConfig& c) {
  return "window " + std::to_string(c.window) + ", dims " + std::to_string(c.dims) + ", latent " + std::to_string(c.latent) +
         ", channels " + std::to_string(c.channels[0]) + "/" + std::to_string(c.channels[1]) + "/" +
         std::to_string(c.channels[2]) + ", final channels " + std::to_string(c.final_channels) + ", kernel " +
         std::to_string(c.final_kernel) + ", upsample " + c.upsample;
}

// The types the commands rely on for the keys of a model's info.
void check_info(const nlohmann::json& info, const std::string& context) {
  if (!info.is_object()) throw Error(context + ": 'info' must be an object, got " + std::string(info.type_name()));
  auto expect = [&](const char* key, bool ok, const char* type) {
    if (info.contains(key) && !ok) throw Error(context + ": info '" + key + "' must be " + type + ", got " + info[key].dump().substr(0, 60));
  };
  auto is = [&](const char* key, bool (nlohmann::json::*test)() const noexcept) { return !info.contains(key) || (info[key].*test)(); };
  expect("epoch", is("epoch", &nlohmann::json::is_number_integer), "an integer");
  expect("batch", is("batch", &nlohmann::json::is_number_integer), "an integer");
  expect("best_epoch", is("best_epoch", &nlohmann::json::is_number_integer), "an integer");
  expect("dataset_fingerprint", is("dataset_fingerprint", &nlohmann::json::is_string), "a string");
  expect("learning_rate", is("learning_rate", &nlohmann::json::is_number), "a number");
  expect("wall_seconds", is("wall_seconds", &nlohmann::json::is_number), "a number");
  expect("train", is("train", &nlohmann::json::is_object), "an object");
  expect("partial", is("partial", &nlohmann::json::is_object), "an object");
  expect("label_names", is("label_names", &nlohmann::json::is_array), "a list");
  expect("best_test_recon_mse", !info.contains("best_test_recon_mse") || info["best_test_recon_mse"].is_number() ||
                                    info["best_test_recon_mse"].is_null(), "a number or null");
  if (info.contains("learning_rate")) {
    const double lr = info["learning_rate"].get<double>();
    if (!std::isfinite(lr) || lr <= 0) throw Error(context + ": info 'learning_rate' must be a positive number");
  }
}

}  // namespace

Model Model::load(const std::string& path) {
  init_threads();
  output::check_input_file(path, "model '" + path + "'", "a model file");
  std::vector<std::uint8_t> bytes;
  try {
    bytes = npy::read_file(path);
  } catch (const Error& e) {
    throw Error("cannot read model '" + path + "': " + e.what());
  }
  torch::serialize::InputArchive archive;
  nlohmann::json meta;
  try {
    archive.load_from(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    c10::IValue v;
    if (!archive.try_read("meta", v) || !v.isString()) throw Error("model '" + path + "': not a natlab model (no meta)");
    meta = nlohmann::json::parse(v.toStringRef());
  } catch (const c10::Error& e) {
    throw Error("cannot read model '" + path + "': " + e.what_without_backtrace());
  } catch (const nlohmann::json::exception& e) {
    throw Error("model '" + path + "': bad meta: " + e.what());
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {  // e.g. std::bad_alloc for a record claiming gigabytes
    throw Error("cannot read model '" + path + "': " + e.what());
  }
  const std::string context = "model '" + path + "': meta";
  if (!meta.is_object()) throw Error(context + ": expected an object, got " + std::string(meta.type_name()));
  if (!meta.contains("format") || meta["format"] != kModelFormat)
    throw Error("model '" + path + "': format is not " + std::string(kModelFormat));
  if (!meta.contains("version") || meta["version"] != kModelVersion)
    throw Error("model '" + path + "': unsupported version " + (meta.contains("version") ? meta["version"].dump() : "(none)"));
  if (!meta.contains("config")) throw Error(context + ": 'config' is missing");

  ModelConfig config;
  try {
    config = ModelConfig::from_json(meta["config"]);
  } catch (const Error& e) {
    throw Error("model '" + path + "': " + e.what());
  }
  Model m = [&] {
    try {
      return Model(config);
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {  // c10::Error, std::bad_alloc
      throw Error("model '" + path + "': cannot build the network of its config (" + config_summary(config) + "): " + e.what());
    }
  }();
  auto& impl = *m.impl_;
  impl.mean = json_get<std::vector<float>>(meta, "mean", "a list of numbers", context);
  impl.std = json_get<std::vector<float>>(meta, "std", "a list of numbers", context);
  if (!meta["skeleton"].is_object()) throw Error(context + ": 'skeleton' must be an object");
  impl.skeleton.names = json_get<std::vector<std::string>>(meta["skeleton"], "names", "a list of strings", context + " skeleton");
  impl.skeleton.parents = json_get<std::vector<int>>(meta["skeleton"], "parents", "a list of integers", context + " skeleton");
  impl.fps = json_get<double>(meta, "fps", "a number", context);
  impl.info = meta.contains("info") ? meta["info"] : nlohmann::json();
  check_info(impl.info, context);
  if (impl.mean.size() != static_cast<std::size_t>(impl.config.dims) || impl.std.size() != impl.mean.size())
    throw Error("model '" + path + "': normalisation statistics do not have " + std::to_string(impl.config.dims) +
                " channels");
  npy::check_finite(impl.mean, {impl.config.dims}, context + " 'mean' (channel)", 1e6);
  npy::check_finite(impl.std, {impl.config.dims}, context + " 'std' (channel)", 1e6);
  for (std::size_t d = 0; d < impl.std.size(); ++d)
    if (impl.std[d] < 0) throw Error(context + " 'std' (channel): negative value at [" + std::to_string(d) + "]");
  if (impl.skeleton.names.size() != impl.skeleton.parents.size())
    throw Error(context + ": skeleton has " + std::to_string(impl.skeleton.names.size()) + " names but " +
                std::to_string(impl.skeleton.parents.size()) + " parents");
  if (!std::isfinite(impl.fps) || impl.fps <= 0 || impl.fps > 10000)
    throw Error(context + ": 'fps' must be a positive number, got " + meta["fps"].dump());

  try {
    check_stored_tensors(archive, bytes, path);
    const auto expected = tensor_shapes(*impl.net);
    torch::serialize::InputArchive weights;
    archive.read("model", weights);
    impl.net->load(weights);
    const auto loaded = tensor_shapes(*impl.net);
    for (const auto& [name, want] : expected) {
      const auto& got = loaded.at(name);
      if (got.shape != want.shape || got.dtype != want.dtype)
        throw Error("model '" + path + "': tensor '" + name + "' is " + std::string(got.dtype.name()) + " " +
                    shape_string(got.shape) + ", its config (" + config_summary(impl.config) + ") needs " +
                    std::string(want.dtype.name()) + " " + shape_string(want.shape) + ": the config does not match the weights");
    }
    torch::serialize::InputArchive opt;
    if (archive.try_read("optimizer", opt)) {
      impl.make_optimizer(impl.info.value("learning_rate", 1e-3));
      impl.optimizer->load(opt);
      for (const auto& group : impl.optimizer->param_groups())
        for (const auto& p : group.params()) {
          auto it = impl.optimizer->state().find(c10::guts::to_string(p.unsafeGetTensorImpl()));
          if (it == impl.optimizer->state().end()) continue;
          const auto& st = static_cast<const torch::optim::AdamParamState&>(*it->second);
          if (!st.exp_avg().defined() || !st.exp_avg_sq().defined() || st.exp_avg().sizes() != p.sizes() ||
              st.exp_avg_sq().sizes() != p.sizes())
            throw Error("model '" + path + "': the optimiser state does not match the weights (corrupt file)");
        }
    }
    torch::Tensor rng;
    if (archive.try_read("rng", rng, /*is_buffer=*/true)) {
      const auto want = at::detail::getDefaultCPUGenerator().get_state();
      if (rng.scalar_type() != want.scalar_type() || rng.numel() != want.numel())
        throw Error("model '" + path + "': the random generator state has " + std::to_string(rng.numel()) + " bytes, expected " +
                    std::to_string(want.numel()) + " (corrupt file)");
      impl.generator_state = rng;
    }
  } catch (const c10::Error& e) {
    throw Error("model '" + path + "': weights do not match its config: " + e.what_without_backtrace());
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error("model '" + path + "': corrupt file: " + e.what());
  }
  return m;
}

std::string last_path(const std::string& model_path) {
  std::filesystem::path p(model_path);
  std::string stem = p.extension() == ".pt" ? p.stem().string() : p.filename().string();
  return (p.parent_path() / (stem + ".last.pt")).string();
}

std::string log_path(const std::string& model_path) {
  std::filesystem::path p(model_path);
  std::string stem = p.extension() == ".pt" ? p.stem().string() : p.filename().string();
  return (p.parent_path() / (stem + ".log.csv")).string();
}

// ---------------------------------------------------------------- loss and evaluation

LossTerms vae_loss(const std::vector<float>& x, const std::vector<float>& recon, const std::vector<float>& mu,
                   const std::vector<float>& logvar, int n, double alpha, int window, double velocity_weight) {
  if (n <= 0 || window <= 0 || x.size() != recon.size() || x.size() % (static_cast<std::size_t>(n) * window) != 0 ||
      mu.size() != logvar.size() || mu.size() % static_cast<std::size_t>(n) != 0)
    throw Error("vae_loss: inconsistent shapes");
  auto l = static_cast<std::int64_t>(mu.size()) / n;
  auto k = static_cast<std::int64_t>(x.size()) / n / window;
  torch::NoGradGuard no_grad;
  auto t = detail::loss_terms(to_tensor(x, {n, window, k}).to(torch::kFloat64),
                              to_tensor(recon, {n, window, k}).to(torch::kFloat64),
                              to_tensor(mu, {n, l}).to(torch::kFloat64), to_tensor(logvar, {n, l}).to(torch::kFloat64),
                              alpha, velocity_weight);
  return {t.total.item<double>(), t.recon.item<double>(), t.kl.item<double>(), t.velocity.item<double>()};
}

double joint_error_mm(const std::vector<float>& a, const std::vector<float>& b, int n, int window, int dims) {
  const int joints = std::min(21, dims / 3);
  double sum = 0;
  long count = 0;
  for (int i = 0; i < n; ++i)
    for (int t = 0; t < window; ++t) {
      std::size_t base = (static_cast<std::size_t>(i) * static_cast<std::size_t>(window) + static_cast<std::size_t>(t)) *
                         static_cast<std::size_t>(dims);
      for (int j = 0; j < joints; ++j) {
        double d2 = 0;
        for (int k = 0; k < 3; ++k) {
          double d = a[base + static_cast<std::size_t>(3 * j + k)] - b[base + static_cast<std::size_t>(3 * j + k)];
          d2 += d * d;
        }
        sum += std::sqrt(d2);
        ++count;
      }
    }
  return count ? 1000.0 * sum / static_cast<double>(count) : 0.0;
}

namespace {
std::vector<float> gather_clips(const Dataset& ds, const std::vector<int>& idx) {
  std::vector<float> out;
  out.reserve(idx.size() * ds.clip_floats());
  for (int i : idx) out.insert(out.end(), ds.clip(i), ds.clip(i) + ds.clip_floats());
  return out;
}
}  // namespace

// ---------------------------------------------------------------- sampling rules

nlohmann::json LatentGaussian::to_json() const {
  double mean_norm = 0, variance = 0;
  for (double m : mean) mean_norm += m * m;
  for (int i = 0; i < dims; ++i)
    for (int k = 0; k <= i; ++k) variance += cholesky[static_cast<std::size_t>(i * dims + k)] * cholesky[static_cast<std::size_t>(i * dims + k)];
  return {{"dims", dims}, {"mean_norm", std::sqrt(mean_norm)}, {"total_variance", variance}};
}

namespace {

// Mean and Cholesky factor of the covariance of n latent means (n × L).
LatentGaussian fit_latent_gaussian(const std::vector<float>& mu, int n, int L) {
  if (n < 2) throw Error("the aggregate posterior needs at least 2 training clips");
  LatentGaussian g;
  g.dims = L;
  g.mean.assign(static_cast<std::size_t>(L), 0.0);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < L; ++k) g.mean[static_cast<std::size_t>(k)] += mu[static_cast<std::size_t>(i * L + k)] / n;
  std::vector<double> cov(static_cast<std::size_t>(L * L), 0.0);
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < L; ++a) {
      double da = mu[static_cast<std::size_t>(i * L + a)] - g.mean[static_cast<std::size_t>(a)];
      for (int b = 0; b <= a; ++b)
        cov[static_cast<std::size_t>(a * L + b)] += da * (mu[static_cast<std::size_t>(i * L + b)] - g.mean[static_cast<std::size_t>(b)]) / (n - 1);
    }
  // Cholesky (lower), with a small ridge so a latent dimension the encoder never uses stays valid.
  g.cholesky.assign(static_cast<std::size_t>(L * L), 0.0);
  for (int a = 0; a < L; ++a)
    for (int b = 0; b <= a; ++b) {
      double sum = cov[static_cast<std::size_t>(a * L + b)] + (a == b ? 1e-6 : 0.0);
      for (int k = 0; k < b; ++k) sum -= g.cholesky[static_cast<std::size_t>(a * L + k)] * g.cholesky[static_cast<std::size_t>(b * L + k)];
      if (a == b) g.cholesky[static_cast<std::size_t>(a * L + a)] = std::sqrt(std::max(sum, 1e-12));
      else g.cholesky[static_cast<std::size_t>(a * L + b)] = sum / g.cholesky[static_cast<std::size_t>(b * L + b)];
    }
  return g;
}

// z = mean + L·ε for the n standard-normal draws of Model::sample_latents.
std::vector<float> draw_from(const LatentGaussian& g, const std::vector<float>& eps, int n) {
  const int L = g.dims;
  std::vector<float> z(eps.size());
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < L; ++a) {
      double v = g.mean[static_cast<std::size_t>(a)];
      for (int k = 0; k <= a; ++k) v += g.cholesky[static_cast<std::size_t>(a * L + k)] * eps[static_cast<std::size_t>(i * L + k)];
      z[static_cast<std::size_t>(i * L + a)] = static_cast<float>(v);
    }
  return z;
}

}  // namespace

LatentGaussian fit_aggregate_posterior(const Model& model, const Dataset& ds) {
  model.check_compatible(ds);
  auto idx = ds.indices(false);
  const int n = static_cast<int>(idx.size());
  if (n < 2) throw Error("the aggregate posterior needs at least 2 training clips");
  std::vector<float> mu, lv;
  model.encode(model.normalise(gather_clips(ds, idx).data(), n), n, mu, lv);
  return fit_latent_gaussian(mu, n, model.config().latent);
}

std::vector<float> draw_latents(const Model& model, const std::string& rule, int n, std::uint64_t seed, const Dataset* ds) {
  std::vector<float> eps = model.sample_latents(n, seed);
  if (rule == "prior") return eps;
  if (rule != "aggregate") throw Error("unknown sampling rule '" + rule + "' (expected prior or aggregate)");
  if (!ds) throw Error("sampling from the aggregate posterior needs the training dataset");
  return draw_from(fit_aggregate_posterior(model, *ds), eps, n);
}

namespace {

// Median cues and the spread of a set of clips (un-normalised, N × T × D), each decoded from the
// origin as a stimulus is.
nlohmann::json motion_summary(const std::vector<float>& clips, int n, const ModelConfig& c, double fps) {
  std::vector<Motion> motions;
  for (int i = 0; i < n; ++i)
    motions.push_back(decode_motion(clips.data() + static_cast<std::size_t>(i) * c.window * c.dims, c.window, fps));
  std::vector<double> planted, high, jitter, bones, frozen;
  std::vector<const Motion*> pointers;
  for (const auto& m : motions) {
    auto cue = measure_cues(m);
    planted.push_back(cue.planted_foot_speed);
    high.push_back(cue.high_frequency_share);
    jitter.push_back(cue.root_jitter);
    bones.push_back(cue.bone_length_cv);
    frozen.push_back(cue.frozen_frames);
    pointers.push_back(&m);
  }
  int with_frozen = 0;
  for (double f : frozen) with_frozen += f > 0;
  return {{"motions", n},
          {"planted_foot_speed_m_per_s", median(planted)},
          {"high_frequency_share", median(high)},
          {"root_jitter_m_per_s2", median(jitter)},
          {"bone_length_cv", median(bones)},
          {"motions_with_frozen_frames", with_frozen},
          {"spread_mm", mean_pairwise_distance_mm(pointers)}};
}

}  // namespace

static nlohmann::json evaluate_motion(const Model& model, const Dataset& ds, const std::vector<int>& test_idx,
                                      const std::vector<float>& test_raw, const std::vector<float>& test_recon,
                                      const LatentGaussian& aggregate) {
  const auto& c = model.config();
  const std::size_t clip = static_cast<std::size_t>(c.window) * static_cast<std::size_t>(c.dims);
  // Orig: the clean test clips (not padded), at most 60 of them, as the stimulus builder picks.
  std::vector<float> orig, recon_clean;
  auto recon_raw = model.unnormalise(test_recon);
  int n_orig = 0;
  for (std::size_t i = 0; i < test_idx.size() && n_orig < 60; ++i) {
    if (ds.provenance[static_cast<std::size_t>(test_idx[i])].padded) continue;
    orig.insert(orig.end(), test_raw.begin() + static_cast<std::ptrdiff_t>(i * clip), test_raw.begin() + static_cast<std::ptrdiff_t>((i + 1) * clip));
    recon_clean.insert(recon_clean.end(), recon_raw.begin() + static_cast<std::ptrdiff_t>(i * clip), recon_raw.begin() + static_cast<std::ptrdiff_t>((i + 1) * clip));
    ++n_orig;
  }
  const int n_gen = 60;
  auto gen = model.unnormalise(model.decode(draw_latents(model, "prior", n_gen, 1), n_gen));
  auto gen_aggregate = model.unnormalise(model.decode(draw_from(aggregate, model.sample_latents(n_gen, 1), n_gen), n_gen));
  nlohmann::json j;
  j["orig"] = motion_summary(orig, n_orig, c, ds.fps);
  j["recon"] = motion_summary(recon_clean, n_orig, c, ds.fps);
  j["gen"] = motion_summary(gen, n_gen, c, ds.fps);
  j["gen_aggregate"] = motion_summary(gen_aggregate, n_gen, c, ds.fps);
  const double orig_spread = j["orig"]["spread_mm"].get<double>();
  j["gen"]["spread_ratio"] = j["gen"]["spread_mm"].get<double>() / orig_spread;
  j["gen_aggregate"]["spread_ratio"] = j["gen_aggregate"]["spread_mm"].get<double>() / orig_spread;
  return j;
}

Evaluation evaluate(const Model& model, const Dataset& ds, int knn_k) {
  model.check_compatible(ds);
  if (knn_k < 1) throw Error("k-NN needs k >= 1");
  const auto& c = model.config();
  auto test_idx = ds.indices(true);
  auto train_idx = ds.indices(false);
  if (test_idx.empty()) throw Error("dataset has no test clips");
  Evaluation ev;
  ev.test_clips = static_cast<int>(test_idx.size());
  ev.train_clips = static_cast<int>(train_idx.size());
  ev.classes = static_cast<int>(ds.label_names.size());
  ev.knn_k = knn_k;
  const int nt = ev.test_clips;

  auto raw = gather_clips(ds, test_idx);
  auto x = model.normalise(raw.data(), nt);
  std::vector<float> mu, lv;
  model.encode(x, nt, mu, lv);
  auto recon = model.decode(mu, nt);
  double se = 0, se_root = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    double d = recon[i] - x[i];
    se += d * d;
    if (static_cast<int>(i % static_cast<std::size_t>(c.dims)) >= c.dims - 3) se_root += d * d;
  }
  ev.recon_mse = se / static_cast<double>(x.size());
  ev.root_velocity_mse = se_root / (static_cast<double>(x.size()) / c.dims * 3);
  const auto recon_raw = model.unnormalise(recon);
  ev.recon_mm = joint_error_mm(raw, recon_raw, nt, c.window, c.dims);
  {
    const std::size_t clip = ds.clip_floats();
    for (int i = 0; i < nt; ++i) {
      const auto at = static_cast<std::ptrdiff_t>(static_cast<std::size_t>(i) * clip);
      const std::vector<float> a(raw.begin() + at, raw.begin() + at + static_cast<std::ptrdiff_t>(clip));
      const std::vector<float> b(recon_raw.begin() + at, recon_raw.begin() + at + static_cast<std::ptrdiff_t>(clip));
      const int label = ds.labels[static_cast<std::size_t>(test_idx[static_cast<std::size_t>(i)])];
      const std::string name = label >= 0 && static_cast<std::size_t>(label) < ds.label_names.size()
                                   ? ds.label_names[static_cast<std::size_t>(label)]
                                   : std::to_string(label);
      auto& e = ev.recon_mm_by_class[name];
      e.recon_mm += (joint_error_mm(a, b, 1, c.window, c.dims) - e.recon_mm) / ++e.clips;  // running mean
    }
  }
  double kl = 0;
  for (std::size_t i = 0; i < mu.size(); ++i) kl += -0.5 * (1 + lv[i] - mu[i] * mu[i] - std::exp(lv[i]));
  ev.kl = kl / nt;
  if (train_idx.empty()) {  // e.g. a take from another rig, all of it evaluated: reconstruction only
    ev.knn_accuracy = ev.knn_accuracy_other_takes = std::nan("");
    return ev;
  }

  // k-NN of test means against training means.
  auto train_raw = gather_clips(ds, train_idx);
  std::vector<float> tmu, tlv;
  model.encode(model.normalise(train_raw.data(), ev.train_clips), ev.train_clips, tmu, tlv);
  const std::size_t L = static_cast<std::size_t>(c.latent);
  std::map<int, int> train_counts;
  for (int i : train_idx) ++train_counts[ds.labels[static_cast<std::size_t>(i)]];
  int majority = std::max_element(train_counts.begin(), train_counts.end(),
                                  [](auto& a, auto& b) { return a.second < b.second; })->first;
  int correct = 0, correct_other = 0, majority_hits = 0;
  std::vector<std::pair<double, int>> all, other;
  // The majority label of the k nearest (ties: the label met first).
  auto vote = [](std::vector<std::pair<double, int>>& dist, int knn) {
    int k = std::min<int>(knn, static_cast<int>(dist.size()));
    if (k == 0) return -1;
    std::partial_sort(dist.begin(), dist.begin() + k, dist.end());
    std::map<int, std::pair<int, double>> votes;  // label → (count, first distance rank)
    for (int r = 0; r < k; ++r) {
      auto& v = votes[dist[static_cast<std::size_t>(r)].second];
      if (v.first == 0) v.second = r;
      ++v.first;
    }
    int best = -1, best_count = -1;
    double best_rank = 0;
    for (auto& [label, v] : votes)
      if (v.first > best_count || (v.first == best_count && v.second < best_rank)) {
        best = label, best_count = v.first, best_rank = v.second;
      }
    return best;
  };
  for (int i = 0; i < nt; ++i) {
    all.clear();
    other.clear();
    const int take = ds.provenance[static_cast<std::size_t>(test_idx[static_cast<std::size_t>(i)])].source;
    for (std::size_t j = 0; j < train_idx.size(); ++j) {
      double d = 0;
      for (std::size_t k = 0; k < L; ++k) {
        double e = mu[static_cast<std::size_t>(i) * L + k] - tmu[j * L + k];
        d += e * e;
      }
      std::pair<double, int> entry{d, ds.labels[static_cast<std::size_t>(train_idx[j])]};
      all.push_back(entry);
      if (ds.provenance[static_cast<std::size_t>(train_idx[j])].source != take) other.push_back(entry);
    }
    int truth = ds.labels[static_cast<std::size_t>(test_idx[static_cast<std::size_t>(i)])];
    correct += vote(all, knn_k) == truth;
    correct_other += vote(other, knn_k) == truth;
    majority_hits += majority == truth;
  }
  ev.knn_accuracy = static_cast<double>(correct) / nt;
  ev.knn_accuracy_other_takes = static_cast<double>(correct_other) / nt;
  ev.chance_majority = static_cast<double>(majority_hits) / nt;
  ev.chance_uniform = ev.classes ? 1.0 / ev.classes : 0.0;
  ev.motion = evaluate_motion(model, ds, test_idx, raw, recon, fit_latent_gaussian(tmu, ev.train_clips, c.latent));
  // The goals of issue 9, on the raw model output (no foot lock).
  const auto& gen = ev.motion["gen"];
  auto goal = [](double value, const char* op, double target) {
    bool met = std::string(op) == "<=" ? value <= target : value >= target;
    return nlohmann::json{{"value", value}, {"target", std::string(op) + " " + std::to_string(target).substr(0, 4)}, {"met", met}};
  };
  ev.motion["goals"] = {
      {"gen_high_frequency_share", goal(gen["high_frequency_share"].get<double>(), "<=", 0.05)},
      {"gen_planted_foot_speed_m_per_s", goal(gen["planted_foot_speed_m_per_s"].get<double>(), "<=", 0.05)},
      {"test_recon_mm_unseen_takes", goal(ev.recon_mm, "<=", 20)},
      {"gen_spread_ratio", goal(gen["spread_ratio"].get<double>(), ">=", 0.6)},
      {"orig_motions_with_frozen_frames", goal(ev.motion["orig"]["motions_with_frozen_frames"].get<double>(), "<=", 0)},
      {"knn_accuracy_other_takes", goal(ev.knn_accuracy_other_takes, ">=", 0.61)}};
  return ev;
}

}  // namespace natlab
