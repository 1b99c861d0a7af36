// The model file: TorchScript-compatible archive of weights, normalisation, config and meta
// (save_model_file / Model::save), and Model::load, which checks every stored tensor against the
// config before libtorch reads it.
#include <unistd.h>

#include <filesystem>
#include <cstring>
#include <map>
#include <set>

#include <ATen/CPUGeneratorImpl.h>
#include <caffe2/serialize/inline_container.h>

#include "core/error.hpp"
#include "core/npy.hpp"
#include "core/output_file.hpp"
#include "generator/model.hpp"
#include "generator/vae.hpp"

namespace natlab {

using detail::json_get;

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
  if (impl.latent_prior) meta["latent_prior"] = impl.latent_prior->to_json();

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
  if (impl.generator_state.defined() && with_training_state)
    archive.write("rng", impl.generator_state, /*is_buffer=*/true);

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
void collect_tensors(torch::serialize::InputArchive& archive, const std::string& prefix,
                     std::vector<StoredTensor>& out, int depth) {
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
void check_stored_tensors(torch::serialize::InputArchive& archive,
                          const std::vector<std::uint8_t>& bytes, const std::string& path) {
  std::vector<StoredTensor> tensors;
  collect_tensors(archive, "", tensors, 0);
  std::vector<std::size_t> storage_bytes;
  std::set<const void*> seen;
  for (const auto& [name, t] : tensors) {
    if (!t.device().is_cpu())
      throw Error("model '" + path + "': tensor '" + name + "' is not a CPU tensor");
    if (t.numel() > 0) {
      std::int64_t last = t.storage_offset();
      if (last < 0)
        throw Error("model '" + path + "': corrupt file: tensor '" + name +
                    "' has a negative storage offset");
      for (std::int64_t k = 0; k < t.dim(); ++k) {
        if (t.stride(k) < 0)
          throw Error("model '" + path + "': corrupt file: tensor '" + name +
                      "' has a negative stride");
        last += (t.size(k) - 1) * t.stride(k);
      }
      const auto needed = static_cast<std::size_t>(last + 1) * t.element_size();
      if (needed > t.storage().nbytes())
        throw Error("model '" + path + "': corrupt file: tensor '" + name + "' of shape " +
                    shape_string(t.sizes()) + " needs " + std::to_string(needed) +
                    " bytes, its storage holds " + std::to_string(t.storage().nbytes()));
    }
    if (t.storage() && seen.insert(t.storage().unsafeGetStorageImpl()).second)
      storage_bytes.push_back(t.storage().nbytes());
  }
  // Each storage claims a record (data/N) of the file of at least its size.
  std::vector<std::pair<std::size_t, std::string>> records;  // size, name
  caffe2::serialize::PyTorchStreamReader reader(std::make_shared<MemoryReader>(bytes));
  for (const auto& record : reader.getAllRecords())
    if (record.rfind("data/", 0) == 0)
      records.emplace_back(std::get<1>(reader.getRecord(record)), record);
  std::sort(storage_bytes.rbegin(), storage_bytes.rend());
  std::sort(records.rbegin(), records.rend());
  if (storage_bytes.size() > records.size())
    throw Error("model '" + path + "': corrupt file: " + std::to_string(storage_bytes.size()) +
                " tensor storages but " + std::to_string(records.size()) + " data records");
  for (std::size_t i = 0; i < storage_bytes.size(); ++i)
    if (storage_bytes[i] > records[i].first) {
      // Name a record that no storage matches exactly: the shortened one.
      std::multiset<std::size_t> sizes(storage_bytes.begin(), storage_bytes.end());
      std::string odd;
      for (auto it = records.rbegin(); it != records.rend() && odd.empty(); ++it) {
        auto match = sizes.find(it->first);
        if (match != sizes.end())
          sizes.erase(match);
        else
          odd = " (record " + it->second + " holds " + std::to_string(it->first) + " bytes)";
      }
      throw Error("model '" + path + "': corrupt file: a tensor storage of " +
                  std::to_string(storage_bytes[i]) + " bytes has fewer bytes of data in the file" +
                  odd + ": a truncated record");
    }
  for (const auto& [name, t] : tensors) {
    if (!t.is_floating_point() || t.numel() == 0) continue;
    auto flat = t.reshape(-1);
    auto bad = (~torch::isfinite(flat)).nonzero();
    if (bad.size(0) == 0) continue;
    const std::int64_t i = bad[0][0].item<std::int64_t>();
    char value[32];
    std::snprintf(value, sizeof value, "%g", flat[i].item<double>());
    throw Error(
        "model '" + path + "': tensor '" + name + "' holds the non-finite value " + value + " at " +
        npy::index_string(std::vector<std::int64_t>(t.sizes().begin(), t.sizes().end()), i));
  }
}

struct ExpectedTensor {
  std::vector<std::int64_t> shape;
  caffe2::TypeMeta dtype;
};

std::map<std::string, ExpectedTensor> tensor_shapes(const torch::nn::Module& net) {
  std::map<std::string, ExpectedTensor> out;
  for (const auto& p : net.named_parameters())
    out[p.key()] = {p.value().sizes().vec(), p.value().dtype()};
  for (const auto& b : net.named_buffers())
    out[b.key()] = {b.value().sizes().vec(), b.value().dtype()};
  return out;
}

std::string config_summary(const ModelConfig& c) {
  return "window " + std::to_string(c.window) + ", dims " + std::to_string(c.dims) + ", latent " +
         std::to_string(c.latent) + ", channels " + std::to_string(c.channels[0]) + "/" +
         std::to_string(c.channels[1]) + "/" + std::to_string(c.channels[2]) + ", final channels " +
         std::to_string(c.final_channels) + ", kernel " + std::to_string(c.final_kernel) +
         ", upsample " + c.upsample;
}

// The types the commands rely on for the keys of a model's info.
void check_info(const nlohmann::json& info, const std::string& context) {
  if (!info.is_object())
    throw Error(context + ": 'info' must be an object, got " + std::string(info.type_name()));
  auto expect = [&](const char* key, bool ok, const char* type) {
    if (info.contains(key) && !ok)
      throw Error(context + ": info '" + key + "' must be " + type + ", got " +
                  info[key].dump().substr(0, 60));
  };
  auto is = [&](const char* key, bool (nlohmann::json::*test)() const noexcept) {
    return !info.contains(key) || (info[key].*test)();
  };
  expect("epoch", is("epoch", &nlohmann::json::is_number_integer), "an integer");
  expect("batch", is("batch", &nlohmann::json::is_number_integer), "an integer");
  expect("best_epoch", is("best_epoch", &nlohmann::json::is_number_integer), "an integer");
  expect("dataset_fingerprint", is("dataset_fingerprint", &nlohmann::json::is_string), "a string");
  expect("learning_rate", is("learning_rate", &nlohmann::json::is_number), "a number");
  expect("wall_seconds", is("wall_seconds", &nlohmann::json::is_number), "a number");
  expect("train", is("train", &nlohmann::json::is_object), "an object");
  expect("partial", is("partial", &nlohmann::json::is_object), "an object");
  expect("label_names", is("label_names", &nlohmann::json::is_array), "a list");
  expect("best_test_recon_mse",
         !info.contains("best_test_recon_mse") || info["best_test_recon_mse"].is_number() ||
             info["best_test_recon_mse"].is_null(),
         "a number or null");
  if (info.contains("learning_rate")) {
    const double lr = info["learning_rate"].get<double>();
    if (!std::isfinite(lr) || lr <= 0)
      throw Error(context + ": info 'learning_rate' must be a positive number");
  }
}

}  // namespace

Model Model::load(const std::string& path) {
  detail::init_threads();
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
    if (!archive.try_read("meta", v) || !v.isString())
      throw Error("model '" + path + "': not a natlab model (no meta)");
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
  if (!meta.is_object())
    throw Error(context + ": expected an object, got " + std::string(meta.type_name()));
  if (!meta.contains("format") || meta["format"] != kModelFormat)
    throw Error("model '" + path + "': format is not " + std::string(kModelFormat));
  if (!meta.contains("version") || meta["version"] != kModelVersion)
    throw Error("model '" + path + "': unsupported version " +
                (meta.contains("version") ? meta["version"].dump() : "(none)"));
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
      throw Error("model '" + path + "': cannot build the network of its config (" +
                  config_summary(config) + "): " + e.what());
    }
  }();
  auto& impl = *m.impl_;
  impl.mean = json_get<std::vector<float>>(meta, "mean", "a list of numbers", context);
  impl.std = json_get<std::vector<float>>(meta, "std", "a list of numbers", context);
  if (!meta["skeleton"].is_object()) throw Error(context + ": 'skeleton' must be an object");
  impl.skeleton.names = json_get<std::vector<std::string>>(
      meta["skeleton"], "names", "a list of strings", context + " skeleton");
  impl.skeleton.parents = json_get<std::vector<int>>(meta["skeleton"], "parents",
                                                     "a list of integers", context + " skeleton");
  impl.fps = json_get<double>(meta, "fps", "a number", context);
  impl.info = meta.contains("info") ? meta["info"] : nlohmann::json();
  check_info(impl.info, context);
  if (meta.contains("latent_prior"))
    impl.latent_prior =
        LatentPrior::from_json(meta["latent_prior"], impl.config.latent, context + " latent_prior");
  if (impl.mean.size() != static_cast<std::size_t>(impl.config.dims) ||
      impl.std.size() != impl.mean.size())
    throw Error("model '" + path + "': normalisation statistics do not have " +
                std::to_string(impl.config.dims) + " channels");
  npy::check_finite(impl.mean, {impl.config.dims}, context + " 'mean' (channel)", 1e6);
  npy::check_finite(impl.std, {impl.config.dims}, context + " 'std' (channel)", 1e6);
  for (std::size_t d = 0; d < impl.std.size(); ++d)
    if (impl.std[d] < 0)
      throw Error(context + " 'std' (channel): negative value at [" + std::to_string(d) + "]");
  if (impl.skeleton.names.size() != impl.skeleton.parents.size())
    throw Error(context + ": skeleton has " + std::to_string(impl.skeleton.names.size()) +
                " names but " + std::to_string(impl.skeleton.parents.size()) + " parents");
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
        throw Error("model '" + path + "': tensor '" + name + "' is " +
                    std::string(got.dtype.name()) + " " + shape_string(got.shape) +
                    ", its config (" + config_summary(impl.config) + ") needs " +
                    std::string(want.dtype.name()) + " " + shape_string(want.shape) +
                    ": the config does not match the weights");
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
          if (!st.exp_avg().defined() || !st.exp_avg_sq().defined() ||
              st.exp_avg().sizes() != p.sizes() || st.exp_avg_sq().sizes() != p.sizes())
            throw Error("model '" + path +
                        "': the optimiser state does not match the weights (corrupt file)");
        }
    }
    torch::Tensor rng;
    if (archive.try_read("rng", rng, /*is_buffer=*/true)) {
      const auto want = at::detail::getDefaultCPUGenerator().get_state();
      if (rng.scalar_type() != want.scalar_type() || rng.numel() != want.numel())
        throw Error("model '" + path + "': the random generator state has " +
                    std::to_string(rng.numel()) + " bytes, expected " +
                    std::to_string(want.numel()) + " (corrupt file)");
      impl.generator_state = rng;
    }
  } catch (const c10::Error& e) {
    throw Error("model '" + path +
                "': weights do not match its config: " + e.what_without_backtrace());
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

}  // namespace natlab
