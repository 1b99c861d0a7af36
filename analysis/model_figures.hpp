#pragma once
// The model's figures (docs/model.md, "Figures") as panel figures (figure.hpp), from plain
// numbers, so that they need neither libtorch nor a model: `natlab figure latent` and
// `natlab figure trajectory` (natlab-model) compute the numbers, `natlab figure training`
// reads them from a training log.
#include <string>
#include <vector>

#include "analysis/embedding.hpp"
#include "analysis/figure.hpp"

namespace natlab::analysis {

// ---- latent: PCA and t-SNE of latent means ----
struct LatentPoints {
  int latent = 0;                        // dimensions of a latent vector
  std::vector<double> test;              // n × latent: the test clips' latent means
  std::vector<int> labels;               // n: indices into label_names
  std::vector<std::string> label_names;  // every class of the dataset
  std::vector<double> gen;               // m × latent: the generated motions' latents (m ≥ 0)
  std::string gen_label = "Gen";
};
// `method`: "pca" (the test points' first two principal components, Gen projected onto them),
// "tsne" (one t-SNE map of test and Gen points together) or "both" (two panels). A class is
// drawn in one colour and shape, listed in the legend when the test set holds it; Gen is a black
// ×. Throws natlab::Error for another method or too few points.
PanelFigureSpec latent_figure(const LatentPoints& points, const std::string& method,
                              const TsneOptions& tsne_options, const std::string& title);

// ---- trajectory: joints over time, a clip against its reconstruction ----
struct JointTrack {
  std::string joint;
  std::vector<double> original, reconstruction;  // frames × 3 (x, y, z), metres
};
// A row per joint, a column per axis: position against time (seconds at `fps`).
PanelFigureSpec trajectory_figure(const std::vector<JointTrack>& tracks, double fps,
                                  const std::string& frame_name, const std::string& title);

// ---- training: the curves of a training log ----
struct TrainingEpoch {
  int epoch = 0;
  double alpha = 0, train_loss = 0, train_recon = 0, train_kl = 0, test_recon_mse = 0,
         test_recon_mm = 0, test_kl = 0, seconds = 0;
  bool best = false;
};
// A training log (generator/model.hpp, log_path): a header naming at least the columns epoch,
// alpha, train_loss, train_recon, train_kl, test_recon_mm, test_kl and best, in any order, then a
// row per epoch. Throws natlab::Error "FILE:LINE: what is wrong" for a malformed log.
std::vector<TrainingEpoch> read_training_log(const std::string& path);
// Panels: training loss and reconstruction, KL (train and test), α, test error (mm), per epoch,
// a dashed line at the last epoch marked best (the snapshot that became the model).
PanelFigureSpec training_figure(const std::vector<TrainingEpoch>& log, const std::string& title);

}  // namespace natlab::analysis
