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
          {"alpha",
           {{"warmup", c.alpha.warmup}, {"ramp", c.alpha.ramp}, {"alpha_max", c.alpha.alpha_max}}},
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

const char* kLogHeader =
    "epoch,alpha,train_loss,train_recon,train_kl,test_recon_mse,test_recon_mm,test_kl,seconds,best";

std::string log_row(const EpochStats& s) {
  std::ostringstream o;
  o.precision(8);
  o << s.epoch << ',' << s.alpha << ',' << s.train_loss << ',' << s.train_recon << ',' << s.train_kl
    << ',' << s.test_recon_mse << ',' << s.test_recon_mm << ',' << s.test_kl << ',' << s.seconds
    << ',' << (s.best ? 1 : 0);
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
      throw error_at(path, line_no,
                     "expected an epoch number, found '" + first.substr(0, 40) + "'");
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
std::vector<float> gather(const Dataset& ds, const std::vector<int>& idx, bool reversed_copies,
                          bool mirrored_copies = false) {
  std::vector<float> out;
  out.reserve(idx.size() * ds.clip_floats() * (reversed_copies ? 2 : 1) *
              (mirrored_copies ? 2 : 1));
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
    throw Error("train: learning rate must be a positive number (at most 10), got " +
                number_text(learning_rate));
  if (lr_schedule != "constant" && lr_schedule != "cosine")
    throw Error("train: learning-rate schedule must be constant or cosine, got '" + lr_schedule +
                "'");
  if (!non_negative(weight_decay))
    throw Error("train: weight decay must be >= 0, got " + number_text(weight_decay));
  if (!non_negative(clip_grad))
    throw Error("train: gradient clipping norm must be >= 0, got " + number_text(clip_grad));
  if (alpha.warmup < 0)
    throw Error("train: warm-up epochs must be >= 0, got " + std::to_string(alpha.warmup));
  if (alpha.ramp < 0)
    throw Error("train: ramp epochs must be >= 0, got " + std::to_string(alpha.ramp));
  if (!non_negative(alpha.alpha_max))
    throw Error("train: alpha max must be >= 0, got " + number_text(alpha.alpha_max));
  if (threads < 0 || threads > 4096)
    throw Error("train: threads must be 0 (all cores) to 4096, got " + std::to_string(threads));
}

namespace {

using Clock = std::chrono::steady_clock;

// Figures summed over the batches of the epoch so far (saved with a mid-epoch checkpoint).
struct EpochSums {
  double loss = 0, recon = 0, kl = 0, count = 0, seconds = 0;
  nlohmann::json to_json() const {
    return {{"loss", loss}, {"recon", recon}, {"kl", kl}, {"count", count}, {"seconds", seconds}};
  }
};

// One training run, in the steps train() takes: start (a new model, or the state of a stopped
// run), load the data, then per epoch train_epoch → test → keep. As the libtorch C++ examples
// split train() and test().
class TrainingRun {
 public:
  TrainingRun(const Dataset& ds, const ModelConfig& model_config, const TrainConfig& config,
              const std::string& out, const std::string& resume)
      : config_(config),
        out_(out),
        resume_(resume),
        last_(last_path(out)),
        log_(log_path(out)),
        model_(!resume.empty()             ? Model::load(resume)
               : !config.init_from.empty() ? Model::load(config.init_from)
                                           : Model(model_config, config.seed)),
        impl_(model_.impl()) {
    impl_.latent_prior.reset();  // fitted to the weights this run changes
    if (!resume.empty())
      restore(ds);
    else if (!config.init_from.empty())
      start_from_weights(ds);
    else
      model_.set_normalisation(ds);
    config_.validate();  // a resumed run's stored settings too
    if (config_.threads > 0) torch::set_num_threads(config_.threads);
    if (!impl_.optimizer) impl_.make_optimizer(config_.learning_rate);
    impl_.info["learning_rate"] = config_.learning_rate;
    impl_.info["train"] = train_json(config_);
    impl_.info["parameters"] = model_.parameter_count();
    load_data(ds);
    log_rows_ = kept_log(resume.empty() ? std::string() : log_, start_epoch_);
    if (resume.empty() || !std::filesystem::exists(log_)) log_rows_.resize(1);
  }

  int start_epoch() const { return start_epoch_; }
  int epochs() const { return config_.epochs; }

  // Trains one epoch; false when `stop` was asked for before its last batch (the state is then
  // in MODEL.last.pt, to resume from that batch).
  bool train_epoch(int epoch, const TrainCallbacks& callbacks) {
    t_epoch_ = Clock::now();
    auto order = shuffled_order(epoch);
    first_batch_ = 0;
    if (epoch == start_epoch_ && start_batch_ > 0 && impl_.generator_state.defined()) {
      generator_.set_state(impl_.generator_state);  // resume inside the epoch, exactly
      first_batch_ = start_batch_;
    } else {
      generator_.set_current_seed(mix(config_.seed ^ 0x5EEDULL, static_cast<std::uint64_t>(epoch)));
      sums_ = {};
    }
    impl_.net->train();
    for (int b = first_batch_; b < batches_; ++b) {
      train_batch(epoch, b, order);
      if (callbacks.on_batch) callbacks.on_batch(epoch, b + 1, batches_, last_loss_, alpha_);
      if (callbacks.stop && callbacks.stop->load() && b + 1 < batches_) {
        save_state(last_, epoch, b + 1, true);
        return false;
      }
    }
    return true;
  }

  // The epoch's figures: training sums, and the test set encoded to its means (no noise, no ε).
  EpochStats test(int epoch) {
    EpochStats s;
    s.epoch = epoch + 1;
    s.alpha = alpha_;
    s.train_loss = sums_.loss / sums_.count;
    s.train_recon = sums_.recon / sums_.count;
    s.train_kl = sums_.kl / sums_.count;
    // Wall time of the epoch, test included; a resumed epoch adds its batches before the stop.
    s.seconds = std::chrono::duration<double>(Clock::now() - t_epoch_).count() +
                (first_batch_ > 0 ? sums_.seconds : 0);
    if (!n_test_) return s;
    torch::NoGradGuard no_grad;
    auto& net = impl_.net;
    net->eval();
    auto [mu, logvar] = net->encode(test_x_);
    auto recon = net->decode(mu);
    s.test_recon_mse = (recon - test_x_).pow(2).mean().item<double>();
    if (!std::isfinite(s.test_recon_mse))
      throw Error("train: the test reconstruction error became " + number_text(s.test_recon_mse) +
                  " after epoch " + std::to_string(s.epoch) +
                  "; training stopped, the files hold epoch " + std::to_string(epoch) +
                  ". Check the dataset for outliers, or try a lower --lr or --clip-grad");
    s.test_kl = (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp())).sum(1).mean().item<double>();
    const auto& mc = impl_.config;
    s.test_recon_mm = joint_error_mm(test_raw_, model_.unnormalise(to_vector(recon)), n_test_,
                                     mc.window, mc.dims);
    net->train();
    return s;
  }

  // The log row, the model file (every epoch until α has finished annealing, then only on a new
  // lowest test error) and MODEL.last.pt. Marks `s.best` when the model file was rewritten.
  void keep(EpochStats& s, int epoch) {
    const bool annealed = config_.alpha.annealed(epoch);
    if (!annealed || !n_test_ || s.test_recon_mse < best_mse_) {
      if (annealed && n_test_) {
        best_mse_ = s.test_recon_mse;
        best_epoch_ = s.epoch;
      }
      s.best = true;
    }
    sums_ = {};
    log_rows_.push_back(log_row(s));
    write_log(log_, log_rows_);
    if (s.best) {
      impl_.info["test_recon_mse"] = s.test_recon_mse;
      impl_.info["test_recon_mm"] = s.test_recon_mm;
      impl_.info["test_kl"] = s.test_kl;
      impl_.info["alpha"] = s.alpha;
      save_state(out_, s.epoch, 0, false, /*with_training_state=*/false);
    }
    save_state(last_, s.epoch, 0, false);
  }

  // A run resumed after its last epoch still leaves a model file.
  void finish(int epochs_done) {
    if (start_epoch_ >= config_.epochs && !std::filesystem::exists(out_))
      save_state(out_, epochs_done, 0, false, false);
  }

  TrainResult result(int epochs_done, bool interrupted) const {
    TrainResult r;
    r.epochs_done = epochs_done;
    r.interrupted = interrupted;
    r.best_epoch = best_epoch_;
    r.best_test_recon_mse = best_mse_;
    r.seconds = std::chrono::duration<double>(Clock::now() - t_start_).count();
    return r;
  }

 private:
  // The training state of a stopped run: epoch and batch, best snapshot, partial sums.
  void restore(const Dataset& ds) {
    model_.check_compatible(ds);
    const auto& info = impl_.info;
    if (info.value("dataset_fingerprint", std::string()) != ds.fingerprint())
      throw Error("cannot resume from '" + resume_ +
                  "': it was trained on a different dataset (fingerprint " +
                  info.value("dataset_fingerprint", std::string("?")) + ", this dataset " +
                  ds.fingerprint() + ")");
    if (!info.contains("train") || !impl_.optimizer)
      throw Error("cannot resume from '" + resume_ + "': it holds no training state");
    try {
      config_ = train_from_json(info.at("train"), config_);
      start_epoch_ = info.at("epoch").get<int>();
      start_batch_ = info.value("batch", 0);
      if (info.contains("best_test_recon_mse") && info["best_test_recon_mse"].is_number())
        best_mse_ = info["best_test_recon_mse"].get<double>();
      best_epoch_ = info.value("best_epoch", 0);
      prior_seconds_ = info.value("wall_seconds", 0.0);
      if (info.contains("partial")) {
        const auto& p = info["partial"];
        sums_ = {p.at("loss").get<double>(), p.at("recon").get<double>(), p.at("kl").get<double>(),
                 p.at("count").get<double>(), p.at("seconds").get<double>()};
      }
    } catch (const nlohmann::json::exception& e) {
      throw Error("cannot resume from '" + resume_ + "': bad training state: " + e.what());
    }
  }

  // A warm start: the weights of --init and their normalisation (the weights only make sense
  // with the statistics they were trained on), everything else new. The file's own training
  // state, if it has one, is dropped: the optimiser, the epoch count and the best error start
  // over, and the model records where it started from.
  void start_from_weights(const Dataset& ds) {
    model_.check_compatible(ds);
    auto& info = impl_.info;
    nlohmann::json origin = {{"file", config_.init_from},
                             {"epoch", info.value("epoch", 0)},
                             {"dataset_fingerprint", info.value("dataset_fingerprint", "")}};
    if (info.contains("test_recon_mm")) origin["test_recon_mm"] = info["test_recon_mm"];
    if (info.contains("initialised_from")) origin["initialised_from"] = info["initialised_from"];
    for (const char* key : {"epoch", "batch", "best_test_recon_mse", "best_epoch", "wall_seconds",
                            "partial", "train", "test_recon_mse", "test_recon_mm", "test_kl"})
      info.erase(key);
    info["initialised_from"] = origin;
    info["dataset_fingerprint"] = ds.fingerprint();
    info["label_names"] = ds.label_names;
    impl_.optimizer.reset();
    impl_.generator_state = torch::Tensor();
  }

  // Normalised training clips (with time-reversed and mirrored copies) and test clips.
  void load_data(const Dataset& ds) {
    auto train_idx = ds.indices(false), test_idx = ds.indices(true);
    if (train_idx.size() < 2) throw Error("train: the dataset has fewer than 2 training clips");
    const auto& mc = impl_.config;
    n_train_ =
        static_cast<int>(train_idx.size()) * (config_.augment ? 2 : 1) * (config_.mirror ? 2 : 1);
    n_test_ = static_cast<int>(test_idx.size());
    auto train_raw = gather(ds, train_idx, config_.augment, config_.mirror);
    train_x_ =
        to_tensor(model_.normalise(train_raw.data(), n_train_), {n_train_, mc.window, mc.dims});
    test_raw_ = gather(ds, test_idx, false);
    if (n_test_)
      test_x_ =
          to_tensor(model_.normalise(test_raw_.data(), n_test_), {n_test_, mc.window, mc.dims});
    batches_ = (n_train_ + config_.batch - 1) / config_.batch;
    if (n_train_ % config_.batch == 1)
      --batches_;  // batch norm needs 2 clips; drop a final single clip
    if (start_epoch_ < 0 || start_batch_ < 0 || (start_batch_ > 0 && start_batch_ >= batches_))
      throw Error("cannot resume from '" + resume_ + "': it stopped at epoch " +
                  std::to_string(start_epoch_) + ", batch " + std::to_string(start_batch_) +
                  ", which is not a point of this run (" + std::to_string(batches_) +
                  " batches per epoch)");
  }

  torch::Tensor shuffled_order(int epoch) const {
    std::vector<std::int64_t> perm(static_cast<std::size_t>(n_train_));
    std::iota(perm.begin(), perm.end(), 0);
    std::mt19937_64 shuffle_rng(mix(config_.seed, static_cast<std::uint64_t>(epoch)));
    std::shuffle(perm.begin(), perm.end(), shuffle_rng);
    return torch::from_blob(perm.data(), {n_train_}, torch::kInt64).clone();
  }

  void train_batch(int epoch, int b, const torch::Tensor& order) {
    const auto t_batch = Clock::now();
    const int lo = b * config_.batch, hi = std::min(n_train_, lo + config_.batch);
    auto x = train_x_.index_select(0, order.slice(0, lo, hi));
    const double progress = epoch + static_cast<double>(b) / batches_;  // in epochs
    alpha_ = config_.alpha.at(progress);
    if (config_.lr_schedule == "cosine") {
      const double fraction = std::min(1.0, progress / std::max(1, config_.epochs));
      const double lr = config_.learning_rate * 0.5 * (1 + std::cos(M_PI * fraction));
      for (auto& group : impl_.optimizer->param_groups())
        static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    }
    auto& net = impl_.net;
    const auto& mc = impl_.config;
    auto o = net->forward(x, mc.input_noise, true);
    auto terms = detail::loss_terms(x, o.recon, o.mu, o.logvar, alpha_, mc.velocity_weight);
    auto penalty = torch::zeros({}, torch::kFloat32);
    for (const auto& w : net->penalised_weights()) penalty = penalty + w.pow(2).sum();
    auto loss = terms.total + config_.weight_decay * penalty;
    // A non-finite loss would make every weight NaN: stop before the step, with the files as
    // they were after the last finished epoch.
    if (const double value = loss.item<double>(); !std::isfinite(value))
      throw Error("train: the loss became " + number_text(value) + " in epoch " +
                  std::to_string(epoch + 1) + ", batch " + std::to_string(b + 1) + " of " +
                  std::to_string(batches_) + " (reconstruction " +
                  number_text(terms.recon.item<double>()) + ", KL " +
                  number_text(terms.kl.item<double>()) + "); training stopped, " +
                  (epoch > 0 ? "the files hold epoch " + std::to_string(epoch)
                             : std::string("nothing was written")) +
                  ". Check the dataset for outliers, or try a lower --lr or --clip-grad");
    impl_.optimizer->zero_grad();
    loss.backward();
    if (config_.clip_grad > 0)
      torch::nn::utils::clip_grad_norm_(net->parameters(), config_.clip_grad);
    impl_.optimizer->step();
    const double m = hi - lo;
    last_loss_ = loss.item<double>();
    sums_.loss += last_loss_ * m;
    sums_.recon += terms.recon.item<double>() * m;
    sums_.kl += terms.kl.item<double>() * m;
    sums_.count += m;
    sums_.seconds += std::chrono::duration<double>(Clock::now() - t_batch).count();
  }

  // MODEL.pt (the best snapshot, what sample/evaluate/stimuli use) without Adam's moments and
  // the generator state, a third of the size; MODEL.last.pt with them, for --resume.
  void save_state(const std::string& path, int epoch_done, int next_batch, bool with_partial,
                  bool with_training_state = true) {
    auto& info = impl_.info;
    info["epoch"] = epoch_done;
    info["batch"] = next_batch;
    info["best_test_recon_mse"] =
        std::isfinite(best_mse_) ? nlohmann::json(best_mse_) : nlohmann::json();
    info["best_epoch"] = best_epoch_;
    info["wall_seconds"] =
        prior_seconds_ + std::chrono::duration<double>(Clock::now() - t_start_).count();
    if (with_partial)
      info["partial"] = sums_.to_json();
    else
      info.erase("partial");
    impl_.generator_state = generator_.get_state();
    save_model_file(impl_, path, with_training_state);
  }

  const Clock::time_point t_start_ = Clock::now();
  TrainConfig config_;
  const std::string out_, resume_, last_, log_;
  Model model_;
  Model::Impl& impl_;
  at::Generator generator_ =
      at::detail::getDefaultCPUGenerator();  // shares torch's default generator
  int start_epoch_ = 0, start_batch_ = 0, first_batch_ = 0;
  double best_mse_ = INFINITY, prior_seconds_ = 0;
  int best_epoch_ = 0;
  EpochSums sums_;
  Clock::time_point t_epoch_;
  double alpha_ = 0, last_loss_ = 0;
  int n_train_ = 0, n_test_ = 0, batches_ = 0;
  torch::Tensor train_x_, test_x_;
  std::vector<float> test_raw_;
  std::vector<std::string> log_rows_;
};

// Fails before any time is spent on training when the model could not be written.
void check_output_place(const std::string& out) {
  if (out.empty()) throw Error("train: no output model path");
  const std::filesystem::path parent = std::filesystem::path(out).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent))
    throw Error("cannot write model '" + out + "': no directory " + parent.string());
}

}  // namespace

TrainResult train(const Dataset& ds, const ModelConfig& model_config, const TrainConfig& config,
                  const std::string& out, const std::string& resume,
                  const TrainCallbacks& callbacks) {
  check_output_place(out);
  config.validate();
  if (!resume.empty() && !config.init_from.empty())
    throw Error("train: --resume continues a run and --init starts a new one; give one of them");
  TrainingRun run(ds, model_config, config, out, resume);
  int epochs_done = run.start_epoch();
  for (int epoch = run.start_epoch(); epoch < run.epochs(); ++epoch) {
    if (!run.train_epoch(epoch, callbacks)) return run.result(epoch, /*interrupted=*/true);
    EpochStats stats = run.test(epoch);
    run.keep(stats, epoch);
    epochs_done = stats.epoch;
    if (callbacks.on_epoch) callbacks.on_epoch(stats);
    if (callbacks.stop && callbacks.stop->load())
      return run.result(epochs_done, epoch + 1 < run.epochs());
  }
  run.finish(epochs_done);
  return run.result(epochs_done, false);
}

}  // namespace natlab
