#pragma once
// The DGHMM (SPEC §2): a convolutional VAE over windows of the joint-position representation.
// This header is torch-free on purpose; the network lives in vae.cpp / model.cpp, and everything
// here is plain C++ so app/ and tests/ never see libtorch.
//
// A model file (format "natlab-dghmm", version 1) is a torch::serialize archive (TorchScript zip,
// loadable with torch.jit.load in Python) holding the weights, the optimiser state, and a JSON
// string with the config, normalisation statistics, skeleton and training state. See docs/model.md.
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "generator/latent_prior.hpp"
#include "motion/dataset.hpp"

namespace natlab {

inline constexpr const char* kModelFormat = "natlab-dghmm";
inline constexpr int kModelVersion = 1;

// Architecture. Encoder: 3 × Conv1d(k4, s2, p1) over time (T → T/2 → T/4 → T/8) with widths
// channels[0..2], BN + ReLU each; two dense heads to the latent mean and log-variance.
// Decoder: dense z → (T/8) × channels[2] (BN, ReLU); 3 up-sampling layers that double the time
// axis (ConvTranspose1d(k4, s2, p1) as in the thesis, or linear ×2 + Conv1d(k3, p1)) with widths
// channels[1], channels[0], final_channels (BN, ReLU); Conv1d(k25, p12) to D, no BN.
struct ModelConfig {
  int window = 240;  // T, must be divisible by 8
  int dims = 66;     // D
  int latent = 100;
  std::vector<int> channels{32, 48, 64};
  int final_channels = 32;
  int final_kernel = 25;
  double input_noise =
      0.1;  // std of the additive Gaussian input noise (normalised units), training only
  // How the decoder doubles the time axis: "transposed" (the thesis: ConvTranspose1d k4 s2 p1)
  // or "linear" (linear interpolation ×2, then Conv1d k3 p1: no checkerboard pattern, so no
  // frame-to-frame jitter from the up-sampling).
  // Weight of an extra L2 loss on the first time difference of the clip (frame-to-frame
  // velocity, normalised units): 0 is the thesis's loss; > 0 penalises jitter directly.
  // Defaults: "linear" and 1, because trained side by side on the same data they took the
  // share of motion power above 8 Hz of prior samples from 0.40 to 0.010 (real clips: 0.009)
  // at the same reconstruction error (docs/model.md). The thesis's network and loss:
  // upsample = "transposed", velocity_weight = 0.
  std::string upsample = "linear";
  double velocity_weight = 1.0;

  nlohmann::json to_json() const;
  static ModelConfig from_json(const nlohmann::json& j);
  void validate() const;  // throws natlab::Error
};

// α(epoch) = 0 for epoch < warmup, then rises linearly to alpha_max over ramp epochs.
struct AlphaSchedule {
  int warmup = 0;
  int ramp = 40;
  double alpha_max = 1.0;
  double at(double epoch) const;  // epoch may be fractional (per batch)
  bool annealed(int epoch) const { return epoch >= warmup + ramp; }
};

struct TrainConfig {
  int epochs = 400;  // total epochs (a resumed run trains until this count)
  int batch = 256;
  double learning_rate = 2e-3;
  // "constant", or "cosine": the rate falls from learning_rate to 0 along half a cosine over
  // the run's epochs (per batch), so the last epochs settle instead of bouncing.
  std::string lr_schedule = "constant";
  double weight_decay = 1e-4;
  // Largest global gradient norm per batch (0: no clipping). Guards against the VAE's rare
  // runaway batches (latent means blowing up the KL term) without touching ordinary steps.
  double clip_grad = 0;  // L2 weight penalty λ·Σw² (conv and dense weights), in the loss
  AlphaSchedule alpha;
  std::uint64_t seed = 1;
  bool augment = true;  // add time-reversed copies of the training clips
  bool mirror = true;   // add left–right mirrored copies too (of the reversed ones as well)
  int threads = 0;      // 0: all cores
  // Warm start: a model file whose weights (and architecture and normalisation) the run starts
  // from, with a fresh optimiser, schedule and log; empty: new weights from `seed`. A second
  // cosine cycle from a trained model (a warm restart) goes on lowering the test error after the
  // first cycle's rate has reached 0, without retraining from scratch.
  std::string init_from;

  // Throws natlab::Error naming the first option out of range (a negative or NaN rate, …).
  void validate() const;
};

// One epoch's figures, one row of the training log.
struct EpochStats {
  int epoch = 0;  // 1-based number of the epoch just finished
  double alpha = 0;
  double train_loss = 0, train_recon = 0,
         train_kl = 0;        // per clip, normalised units (sum over T×D)
  double test_recon_mse = 0;  // mean squared error per element, normalised
  double test_recon_mm = 0;   // mean joint-position error, millimetres
  double test_kl = 0;         // per clip, nats
  double seconds = 0;         // wall time of the epoch
  bool best = false;          // this epoch's snapshot became the model
};

struct Evaluation {
  int test_clips = 0, train_clips = 0, classes = 0;
  double recon_mse = 0;          // per element, normalised units
  double recon_mm = 0;           // mean Euclidean joint error in the body-local frame, millimetres
  double root_velocity_mse = 0;  // per element on the 3 root-velocity channels, normalised
  // recon_mm per content class of the evaluated clips: error depends on the motion (a dash
  // reconstructs at about 3x the error of a wave), so a take from another rig is judged
  // against Bandai takes of the same kind of motion, not only against the mean.
  struct ClassError {
    int clips = 0;
    double recon_mm = 0;
  };
  std::map<std::string, ClassError> recon_mm_by_class;
  double kl = 0;  // mean KL(q(z|x) ‖ N(0, I)) per clip, nats
  int knn_k = 1;
  double knn_accuracy = 0;     // of test latent means against training latent means
  double chance_majority = 0;  // test accuracy of always answering the most frequent training class
  double chance_uniform = 0;   // 1 / classes
  // k-NN accuracy with neighbours from other takes only (equal to knn_accuracy when the split
  // is by take; stricter for a split by clip, where a clip's neighbour may be its own take).
  double knn_accuracy_other_takes = 0;
  // What participants would see: naturalness cues (motion/naturalness_cues.hpp),
  // medians over motions, of prior samples ("gen"), aggregate-posterior samples
  // ("gen_aggregate"), reconstructions of the test clips ("recon") and the clean test clips
  // themselves ("orig"), each decoded to global positions; spreads (mm) and the goals for generated motion.
  nlohmann::json motion;
  // How samples of one sampling rule compare with the training clips (SampleCheck below):
  // k-NN precision/recall, class coverage, standing, backwards, gait and nearest-clip distances,
  // beside the same figures of the test clips.
  nlohmann::json samples;
  nlohmann::json to_json() const;
};

class Model {
 public:
  Model();  // an untrained network with the default config
  explicit Model(const ModelConfig& config, std::uint64_t seed = 1);
  ~Model();
  Model(Model&&) noexcept;
  Model& operator=(Model&&) noexcept;

  const ModelConfig& config() const;
  std::int64_t parameter_count() const;
  // The normalisation statistics (D each) and metadata stored with the model.
  const std::vector<float>& mean() const;
  const std::vector<float>& std() const;
  const Skeleton& skeleton() const;
  double fps() const;
  const nlohmann::json& info() const;  // dataset fingerprint, epoch, best test error, …
  void set_normalisation(const Dataset& dataset);  // mean, std, skeleton, fps, fingerprint
  // The mixture prior stored with the model (generator/latent_prior.hpp); null when none was
  // fitted. Saved in the model file; training new weights drops it.
  const LatentPrior* latent_prior() const;
  void set_latent_prior(LatentPrior prior);

  // Throws natlab::Error when T, D or the skeleton differ from the dataset's.
  void check_compatible(const Dataset& dataset) const;

  // All in evaluation mode (batch-norm running statistics, no noise).
  // clips: N × T × D normalised. Returns N × latent each.
  void encode(const std::vector<float>& clips, int n, std::vector<float>& mu,
              std::vector<float>& logvar) const;
  // latents N × latent → N × T × D normalised.
  std::vector<float> decode(const std::vector<float>& latents, int n) const;
  // z ~ N(0, I) from a generator seeded with `seed`; bit-reproducible on one machine.
  std::vector<float> sample_latents(int n, std::uint64_t seed) const;

  std::vector<float> normalise(const float* clips, int n) const;
  std::vector<float> unnormalise(const std::vector<float>& clips) const;

  // Atomic: temp file + rename. Without the training state (Adam's moments, the random
  // generator) the file is a third of the size and can be sampled from but not resumed.
  void save(const std::string& path, bool with_training_state = true) const;
  static Model load(const std::string& path);

  struct Impl;
  Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

// The loss of SPEC §2 on plain arrays (shape N × T × D for x and recon, N × latent for mu and
// logvar), as training computes it: recon = Σ(x − x̂)² / N, kl = Σ −½(1 + logσ² − μ² − σ²) / N,
// total = recon + α·kl (the weight penalty is added separately by the trainer).
// With velocity_weight > 0 (clips of `window` frames), velocity = Σ(Δx − Δx̂)² / N over frame-to-
// frame differences and total gains velocity_weight · velocity.
struct LossTerms {
  double total = 0, recon = 0, kl = 0, velocity = 0;
};
LossTerms vae_loss(const std::vector<float>& x, const std::vector<float>& recon,
                   const std::vector<float>& mu, const std::vector<float>& logvar, int n,
                   double alpha, int window = 1, double velocity_weight = 0.0);

// What `evaluate` draws for Evaluation::samples.
struct SampleCheck {
  std::string sampling = "prior";    // a rule of draw_latents
  std::vector<std::string> classes;  // with "mixture": only these classes; empty: all
  int samples = 300;
  std::uint64_t seed = 1;
};

Evaluation evaluate(const Model& model, const Dataset& dataset, int knn_k = 1,
                    const SampleCheck& check = {});

// The aggregate posterior as one Gaussian: mean and covariance of the latent means of the
// training clips. Sampling from it instead of N(0, I) draws where the encoder really puts
// motion (the prior and the aggregate posterior of a VAE disagree when the KL term does not
// reach 0); the trade-off is that it can only show what the training set spans.
struct LatentGaussian {
  int dims = 0;
  std::vector<double> mean;      // dims
  std::vector<double> cholesky;  // dims × dims, lower triangular, row-major: covariance = L·Lᵀ
  nlohmann::json to_json() const;  // summary: dims, mean norm, total variance
};
LatentGaussian fit_aggregate_posterior(const Model& model, const Dataset& dataset);

// The mixture prior of the model's posterior means of the dataset's training clips (one
// mixture per class; generator/latent_prior.hpp). Store it with Model::set_latent_prior.
LatentPrior fit_mixture_prior(const Model& model, const Dataset& dataset,
                              const MixtureOptions& options = {});

// Held-out check of a prior: the mean log-density per clip of the training and of the test clips'
// posterior means under the mixture ("mixture"), under its own class's mixture
// ("mixture_own_class"), under the aggregate Gaussian and under N(0, I).
nlohmann::json mixture_log_likelihoods(const Model& model, const Dataset& dataset,
                                       const LatentPrior& prior);

// Latents for `n` motions by a sampling rule: "prior" (z ~ N(0, I), the thesis), "aggregate"
// (z ~ the training set's aggregate posterior as one Gaussian; needs `dataset`) or "mixture" (the
// model's fitted mixture prior; `classes`: only from those classes, each drawn by its share of
// the training clips; empty: all). Same seed, same latents. Throws natlab::Error for another
// rule, for classes with another rule, and for "mixture" when the model has no fitted prior.
std::vector<float> draw_latents(const Model& model, const std::string& rule, int n,
                                std::uint64_t seed, const Dataset* dataset = nullptr,
                                const std::vector<std::string>& classes = {});
// With the mixture prior: one latent per entry of `classes` (a class name each), e.g. the class
// mix of the Orig set.
std::vector<float> draw_mixture_latents(const Model& model, const std::vector<std::string>& classes,
                                        std::uint64_t seed);

// Torch threads of this process from now on (0: all cores); train has its own --threads.
void set_model_threads(int threads);

struct TrainCallbacks {
  std::function<void(int epoch, int batch, int batches, double loss, double alpha)> on_batch;
  std::function<void(const EpochStats&)> on_epoch;
  const std::atomic<bool>* stop = nullptr;  // checked after every batch; set by a SIGINT handler
};

struct TrainResult {
  int epochs_done = 0;
  bool interrupted = false;
  double best_test_recon_mse = 0;
  int best_epoch = 0;
  double seconds = 0;
};

// Trains on the dataset's training split and writes, atomically:
//   out               the best snapshot (lowest test recon error once α has finished annealing)
//   last_path(out)    the latest state (weights, optimiser, RNG, epoch, batch) for --resume
//   log_path(out)     the per-epoch CSV log
// With resume non-empty, continues the run saved there exactly (config from the file).
TrainResult train(const Dataset& dataset, const ModelConfig& model_config,
                  const TrainConfig& config, const std::string& out, const std::string& resume = {},
                  const TrainCallbacks& callbacks = {});

std::string last_path(const std::string& model_path);  // models/x.pt → models/x.last.pt
std::string log_path(const std::string& model_path);   // models/x.pt → models/x.log.csv

// Per-joint mean Euclidean error (mm) between two un-normalised clip sets in the body-local
// frame (channels 0..62).
double joint_error_mm(const std::vector<float>& a, const std::vector<float>& b, int n, int window,
                      int dims);

}  // namespace natlab
