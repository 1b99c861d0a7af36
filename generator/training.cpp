// Training of the DGHMM (SPEC §2): Adam, batch 256, reshuffled every epoch, time-reversal
// augmentation, additive input noise, loss = recon + α·KL + λ·Σw², α annealed per batch.
//
// Determinism: the shuffle of epoch e comes from mt19937_64(seed, e); torch's default CPU
// generator (input noise and ε) is reseeded from (seed, e) at the start of every epoch and its
// state is saved with every checkpoint, so a run stopped after any batch and resumed continues
// exactly as if it had not stopped.
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <sstream>

#include <ATen/CPUGeneratorImpl.h>

#include "core/error.hpp"
#include "generator/model.hpp"
#include "generator/vae.hpp"

namespace natlab {
namespace {

std::uint64_t mix(std::uint64_t seed, std::uint64_t epoch) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ULL + epoch + 0x632BE59BD9B4E019ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

nlohmann::json train_json(const TrainConfig& c) {
  return {{"batch", c.batch},
          {"learning_rate", c.learning_rate},
          {"weight_decay", c.weight_decay},
          {"alpha", {{"warmup", c.alpha.warmup}, {"ramp", c.alpha.ramp}, {"alpha_max", c.alpha.alpha_max}}},
          {"seed", c.seed},
          {"augment", c.augment},
          {"mirror", c.mirror},
          {"lr_schedule", c.lr_schedule},
          {"clip_grad", c.clip_grad},
          {"epochs", c.epochs}};
}

TrainConfig train_from_json(const nlohmann::json& j, TrainConfig base) {
  base.batch = j.at("batch").get<int>();
  base.learning_rate = j.at("learning_rate").get<double>();
  base.weight_decay = j.at("weight_decay").get<double>();
  base.alpha.warmup = j.at("alpha").at("warmup").get<int>();
  base.alpha.ramp = j.at("alpha").at("ramp").get<int>();
  base.alpha.alpha_max = j.at("alpha").at("alpha_max").get<double>();
  base.seed = j.at("seed").get<std::uint64_t>();
  base.augment = j.at("augment").get<bool>();
  base.mirror = j.value("mirror", false);  // files from before mirroring existed
  base.lr_schedule = j.value("lr_schedule", std::string("constant"));
  base.clip_grad = j.value("clip_grad", 0.0);
  return base;
}

const char* kLogHeader = "epoch,alpha,train_loss,train_recon,train_kl,test_recon_mse,test_recon_mm,test_kl,seconds,best";

std::string log_row(const EpochStats& s) {
  std::ostringstream o;
  o.precision(8);
  o << s.epoch << ',' << s.alpha << ',' << s.train_loss << ',' << s.train_recon << ',' << s.train_kl << ','
    << s.test_recon_mse << ',' << s.test_recon_mm << ',' << s.test_kl << ',' << s.seconds << ',' << (s.best ? 1 : 0);
  return o.str();
}

// Keeps the log's rows up to `epochs` (the resumed epoch) and returns them, header included.
std::vector<std::string> kept_log(const std::string& path, int epochs) {
  std::vector<std::string> rows{kLogHeader};
  std::ifstream in(path);
  std::string line;
  long line_no = 0;
  while (std::getline(in, line)) {
    if (++line_no == 1 || line.empty()) continue;  // the header
    int epoch = 0;
    const std::string first = line.substr(0, line.find(','));
    auto [ptr, ec] = std::from_chars(first.data(), first.data() + first.size(), epoch);
    if (ec != std::errc() || ptr != first.data() + first.size())
      throw error_at(path, line_no, "expected an epoch number, found '" + first.substr(0, 40) + "'");
    if (epoch <= epochs) rows.push_back(line);
  }
  return rows;
}

void write_log(const std::string& path, const std::vector<std::string>& rows) {
  std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) throw Error("cannot write training log '" + path + "'");
    for (const auto& r : rows) out << r << '\n';
    if (!out.flush()) throw Error("cannot write training log '" + path + "'");
  }
  std::filesystem::rename(tmp, path);
}

// The clips, then (augment) their time-reversed copies, then (mirror) mirrored copies of all
// of those: 1, 2 or 4 clips per dataset clip.
std::vector<float> gather(const Dataset& ds, const std::vector<int>& idx, bool reversed_copies, bool mirrored_copies = false) {
  std::vector<float> out;
  out.reserve(idx.size() * ds.clip_floats() * (reversed_copies ? 2 : 1) * (mirrored_copies ? 2 : 1));
  for (int i : idx) out.insert(out.end(), ds.clip(i), ds.clip(i) + ds.clip_floats());
  if (reversed_copies)
    for (int i : idx) {
      auto r = time_reversed_clip(ds.clip(i), ds.window, ds.origin(i), ds.fps);
      out.insert(out.end(), r.begin(), r.end());
    }
  if (mirrored_copies) {
    const std::size_t n = out.size() / ds.clip_floats();
    for (std::size_t k = 0; k < n; ++k) {
      auto m = mirrored_clip(out.data() + k * ds.clip_floats(), ds.window);
      out.insert(out.end(), m.begin(), m.end());
    }
  }
  return out;
}

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

void TrainConfig::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  auto non_negative = [](double v) { return std::isfinite(v) && v >= 0; };
  if (epochs < 0) throw Error("train: epochs must be >= 0, got " + std::to_string(epochs));
  if (batch < 2) throw Error("train: batch size must be >= 2, got " + std::to_string(batch));
  if (!positive(learning_rate) || learning_rate > 10)
    throw Error("train: learning rate must be a positive number (at most 10), got " + number_text(learning_rate));
  if (lr_schedule != "constant" && lr_schedule != "cosine")
    throw Error("train: learning-rate schedule must be constant or cosine, got '" + lr_schedule + "'");
  if (!non_negative(weight_decay)) throw Error("train: weight decay must be >= 0, got " + number_text(weight_decay));
  if (!non_negative(clip_grad)) throw Error("train: gradient clipping norm must be >= 0, got " + number_text(clip_grad));
  if (alpha.warmup < 0) throw Error("train: warm-up epochs must be >= 0, got " + std::to_string(alpha.warmup));
  if (alpha.ramp < 0) throw Error("train: ramp epochs must be >= 0, got " + std::to_string(alpha.ramp));
  if (!non_negative(alpha.alpha_max)) throw Error("train: alpha max must be >= 0, got " + number_text(alpha.alpha_max));
  if (threads < 0 || threads > 4096) throw Error("train: threads must be 0 (all cores) to 4096, got " + std::to_string(threads));
}

TrainResult train(const Dataset& ds, const ModelConfig& model_config, const TrainConfig& config_in,
                  const std::string& out, const std::string& resume, const TrainCallbacks& callbacks) {
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  if (out.empty()) throw Error("train: no output model path");
  {  // check the output place before spending time on training
    std::filesystem::path parent = std::filesystem::path(out).parent_path();
    if (!parent.empty() && !std::filesystem::is_directory(parent))
      throw Error("cannot write model '" + out + "': no directory " + parent.string());
  }

  TrainConfig config = config_in;
  config.validate();
  Model model = resume.empty() ? Model(model_config, config.seed) : Model::load(resume);
  auto& impl = model.impl();
  int start_epoch = 0, start_batch = 0;
  double best_mse = INFINITY, prior_seconds = 0;
  int best_epoch = 0;
  double part_loss = 0, part_recon = 0, part_kl = 0, part_count = 0, part_seconds = 0;
  if (resume.empty()) {
    model.set_normalisation(ds);
  } else {
    model.check_compatible(ds);
    const auto& info = impl.info;
    if (info.value("dataset_fingerprint", std::string()) != ds.fingerprint())
      throw Error("cannot resume from '" + resume + "': it was trained on a different dataset (fingerprint " +
                  info.value("dataset_fingerprint", std::string("?")) + ", this dataset " + ds.fingerprint() + ")");
    if (!info.contains("train") || !impl.optimizer)
      throw Error("cannot resume from '" + resume + "': it holds no training state");
    try {
      config = train_from_json(info.at("train"), config);
      start_epoch = info.at("epoch").get<int>();
      start_batch = info.value("batch", 0);
      if (info.contains("best_test_recon_mse") && info["best_test_recon_mse"].is_number())
        best_mse = info["best_test_recon_mse"].get<double>();
      best_epoch = info.value("best_epoch", 0);
      prior_seconds = info.value("wall_seconds", 0.0);
      if (info.contains("partial")) {
        const auto& p = info["partial"];
        part_loss = p.at("loss").get<double>();
        part_recon = p.at("recon").get<double>();
        part_kl = p.at("kl").get<double>();
        part_count = p.at("count").get<double>();
        part_seconds = p.at("seconds").get<double>();
      }
    } catch (const nlohmann::json::exception& e) {
      throw Error("cannot resume from '" + resume + "': bad training state: " + e.what());
    }
  }
  config.validate();  // a resumed run's stored settings too
  if (config.threads > 0) torch::set_num_threads(config.threads);
  auto& net = impl.net;
  if (!impl.optimizer) impl.make_optimizer(config.learning_rate);
  impl.info["learning_rate"] = config.learning_rate;
  impl.info["train"] = train_json(config);
  impl.info["parameters"] = model.parameter_count();

  // Data: normalised training clips (with time-reversed copies) and test clips.
  auto train_idx = ds.indices(false), test_idx = ds.indices(true);
  if (train_idx.size() < 2) throw Error("train: the dataset has fewer than 2 training clips");
  const auto& mc = impl.config;
  const int n_train = static_cast<int>(train_idx.size()) * (config.augment ? 2 : 1) * (config.mirror ? 2 : 1);
  const int n_test = static_cast<int>(test_idx.size());
  auto train_raw = gather(ds, train_idx, config.augment, config.mirror);
  torch::Tensor train_x = to_tensor(model.normalise(train_raw.data(), n_train), {n_train, mc.window, mc.dims});
  auto test_raw = gather(ds, test_idx, false);
  torch::Tensor test_x = n_test ? to_tensor(model.normalise(test_raw.data(), n_test), {n_test, mc.window, mc.dims})
                                : torch::Tensor();

  int batches = (n_train + config.batch - 1) / config.batch;
  if (n_train % config.batch == 1) --batches;  // batch norm needs 2 clips; drop a final single clip
  if (start_epoch < 0 || start_batch < 0 || (start_batch > 0 && start_batch >= batches))
    throw Error("cannot resume from '" + resume + "': it stopped at epoch " + std::to_string(start_epoch) + ", batch " +
                std::to_string(start_batch) + ", which is not a point of this run (" + std::to_string(batches) +
                " batches per epoch)");
  const std::string last = last_path(out), log = log_path(out);
  auto log_rows = kept_log(resume.empty() ? std::string() : log, start_epoch);
  if (resume.empty() || !std::filesystem::exists(log)) log_rows.resize(1);

  at::Generator gen = at::detail::getDefaultCPUGenerator();  // a handle sharing the default generator
  TrainResult result;
  result.best_epoch = best_epoch;
  result.best_test_recon_mse = best_mse;

  // MODEL.pt (the best snapshot, what sample/evaluate/stimuli use) without Adam's moments and
  // the generator state, a third of the size; MODEL.last.pt with them, for --resume.
  auto save_state = [&](const std::string& path, int epoch_done, int next_batch, bool with_partial, bool with_training_state = true) {
    impl.info["epoch"] = epoch_done;
    impl.info["batch"] = next_batch;
    impl.info["best_test_recon_mse"] = std::isfinite(best_mse) ? nlohmann::json(best_mse) : nlohmann::json();
    impl.info["best_epoch"] = best_epoch;
    impl.info["wall_seconds"] =
        prior_seconds + std::chrono::duration<double>(clock::now() - t_start).count();
    if (with_partial)
      impl.info["partial"] = {{"loss", part_loss}, {"recon", part_recon}, {"kl", part_kl}, {"count", part_count},
                              {"seconds", part_seconds}};
    else
      impl.info.erase("partial");
    impl.generator_state = gen.get_state();
    save_model_file(impl, path, with_training_state);
  };

  for (int epoch = start_epoch; epoch < config.epochs; ++epoch) {
    const auto t_epoch = clock::now();
    std::vector<std::int64_t> perm(static_cast<std::size_t>(n_train));
    std::iota(perm.begin(), perm.end(), 0);
    std::mt19937_64 shuffle_rng(mix(config.seed, static_cast<std::uint64_t>(epoch)));
    std::shuffle(perm.begin(), perm.end(), shuffle_rng);
    auto perm_t = torch::from_blob(perm.data(), {n_train}, torch::kInt64).clone();

    int first = 0;
    if (epoch == start_epoch && start_batch > 0 && impl.generator_state.defined()) {
      gen.set_state(impl.generator_state);
      first = start_batch;
    } else {
      gen.set_current_seed(mix(config.seed ^ 0x5EEDULL, static_cast<std::uint64_t>(epoch)));
      part_loss = part_recon = part_kl = part_count = part_seconds = 0;
    }
    net->train();
    double alpha = 0;
    for (int b = first; b < batches; ++b) {
      const auto t_batch = clock::now();
      int lo = b * config.batch, hi = std::min(n_train, lo + config.batch);
      auto x = train_x.index_select(0, perm_t.slice(0, lo, hi));
      alpha = config.alpha.at(epoch + static_cast<double>(b) / batches);
      if (config.lr_schedule == "cosine") {
        const double progress = (epoch + static_cast<double>(b) / batches) / std::max(1, config.epochs);
        const double lr = config.learning_rate * 0.5 * (1 + std::cos(M_PI * std::min(1.0, progress)));
        for (auto& group : impl.optimizer->param_groups())
          static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
      }
      auto o = net->forward(x, mc.input_noise, true);
      auto terms = detail::loss_terms(x, o.recon, o.mu, o.logvar, alpha, mc.velocity_weight);
      auto penalty = torch::zeros({}, torch::kFloat32);
      for (const auto& w : net->penalised_weights()) penalty = penalty + w.pow(2).sum();
      auto loss = terms.total + config.weight_decay * penalty;
      // A non-finite loss would make every weight NaN: stop before the step, with the files as
      // they were after the last finished epoch.
      if (const double value = loss.item<double>(); !std::isfinite(value))
        throw Error("train: the loss became " + number_text(value) + " in epoch " + std::to_string(epoch + 1) + ", batch " +
                    std::to_string(b + 1) + " of " + std::to_string(batches) + " (reconstruction " +
                    number_text(terms.recon.item<double>()) + ", KL " + number_text(terms.kl.item<double>()) +
                    "); training stopped, " + (epoch > 0 ? "the files hold epoch " + std::to_string(epoch)
                                                                          : std::string("nothing was written")) +
                    ". Check the dataset for outliers, or try a lower --lr or --clip-grad");
      impl.optimizer->zero_grad();
      loss.backward();
      if (config.clip_grad > 0) torch::nn::utils::clip_grad_norm_(net->parameters(), config.clip_grad);
      impl.optimizer->step();
      const double m = hi - lo;
      part_loss += loss.item<double>() * m;
      part_recon += terms.recon.item<double>() * m;
      part_kl += terms.kl.item<double>() * m;
      part_count += m;
      part_seconds += std::chrono::duration<double>(clock::now() - t_batch).count();
      if (callbacks.on_batch) callbacks.on_batch(epoch, b + 1, batches, loss.item<double>(), alpha);
      if (callbacks.stop && callbacks.stop->load() && b + 1 < batches) {
        save_state(last, epoch, b + 1, true);
        result.interrupted = true;
        result.epochs_done = epoch;
        result.best_epoch = best_epoch;
        result.best_test_recon_mse = best_mse;
        result.seconds = std::chrono::duration<double>(clock::now() - t_start).count();
        return result;
      }
    }

    // Test-set figures with the means (no noise, no sampling).
    EpochStats s;
    s.epoch = epoch + 1;
    s.alpha = alpha;
    s.train_loss = part_loss / part_count;
    s.train_recon = part_recon / part_count;
    s.train_kl = part_kl / part_count;
    if (n_test) {
      torch::NoGradGuard no_grad;
      net->eval();
      auto [mu, logvar] = net->encode(test_x);
      auto recon = net->decode(mu);
      s.test_recon_mse = (recon - test_x).pow(2).mean().item<double>();
      if (!std::isfinite(s.test_recon_mse))
        throw Error("train: the test reconstruction error became " + number_text(s.test_recon_mse) + " after epoch " +
                    std::to_string(s.epoch) + "; training stopped, the files hold epoch " + std::to_string(epoch) +
                    ". Check the dataset for outliers, or try a lower --lr or --clip-grad");
      s.test_kl = (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp())).sum(1).mean().item<double>();
      s.test_recon_mm = joint_error_mm(test_raw, model.unnormalise(to_vector(recon)), n_test, mc.window, mc.dims);
      net->train();
    }
    s.seconds = std::chrono::duration<double>(clock::now() - t_epoch).count() + (first > 0 ? part_seconds : 0);
    // The model file: every epoch until α has finished annealing, then only on a new lowest
    // test reconstruction error.
    const bool annealed = config.alpha.annealed(epoch);
    if (!annealed || (n_test && s.test_recon_mse < best_mse) || (!n_test)) {
      if (annealed && n_test) {
        best_mse = s.test_recon_mse;
        best_epoch = s.epoch;
      }
      s.best = true;
    }
    part_loss = part_recon = part_kl = part_count = part_seconds = 0;
    log_rows.push_back(log_row(s));
    write_log(log, log_rows);
    if (s.best) {
      impl.info["test_recon_mse"] = s.test_recon_mse;
      impl.info["test_recon_mm"] = s.test_recon_mm;
      impl.info["test_kl"] = s.test_kl;
      impl.info["alpha"] = s.alpha;
      save_state(out, s.epoch, 0, false, /*with_training_state=*/false);
    }
    save_state(last, s.epoch, 0, false);
    result.epochs_done = s.epoch;
    if (callbacks.on_epoch) callbacks.on_epoch(s);
    if (callbacks.stop && callbacks.stop->load()) {
      result.interrupted = epoch + 1 < config.epochs;
      break;
    }
  }
  if (start_epoch >= config.epochs && !std::filesystem::exists(out)) save_state(out, start_epoch, 0, false, false);
  result.best_epoch = best_epoch;
  result.best_test_recon_mse = best_mse;
  result.seconds = std::chrono::duration<double>(clock::now() - t_start).count();
  return result;
}

}  // namespace natlab
