#pragma once
// What a set of motions does, compared with real clips: does the figure stand still, travel
// backwards against its facing, step periodically; and how a set of clips covers the real ones
// (k-NN precision and recall, Kynkäänniemi et al. 2019, "Improved precision and recall metric
// for assessing generative models"). Plain C++ (no torch), on global joint positions (metres,
// Y up, standard skeleton) and on the joint-position representation (motion/representation.hpp).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "motion/motion.hpp"

namespace natlab {

struct MotionMeasureOptions {
  // Standing still: the Hips end less than standing_travel_m from where they started (on the
  // floor plane) and the feet move (horizontally) at less than standing_foot_speed_m_per_s on
  // average. Calibrated on the Bandai clips (docs/model.md): gestures stand, walks never do.
  double standing_travel_m = 0.3;
  double standing_foot_speed_m_per_s = 0.15;
  // Moving: the Hips end at least moving_travel_m from where they started; only a moving clip
  // can travel backwards (its displacement along its facing, summed per frame, is negative).
  double moving_travel_m = 0.5;
  double facing_smoothing_frames = 10;  // Gaussian sigma at 60 fps (as the representation's)
  // Gait: the peak of the autocorrelation of left − right foot height over these periods.
  double gait_min_period_s = 0.6, gait_max_period_s = 1.6;
};

struct MotionMeasures {
  double travel_m = 0;            // net floor-plane displacement of the Hips, first to last frame
  double path_m = 0;              // floor-plane path of the Hips, sampled every 0.25 s
  double root_speed_m_per_s = 0;  // path_m / duration
  double forward_m = 0;           // displacement along the facing direction (negative: backwards)
  double foot_speed_m_per_s = 0;  // mean floor-plane speed of the ankles and toes
  double gait_periodicity = 0;    // in [-1, 1]; a steady walk ~0.7–0.9, standing ~0
  bool standing = false, moving = false, backwards = false;
  nlohmann::json to_json() const;
};

MotionMeasures measure_motion(const Motion& motion, const MotionMeasureOptions& options = {});

// ---------------------------------------------------------------- sets of clips

// Features of a clip of the representation (frames × dims, already normalised per channel):
// the mean of every channel over blocks of `block` frames, (frames / block) × dims values.
// Body-local positions and root velocities: independent of where the figure stands and faces.
std::vector<float> representation_features(const float* clip, int frames, int dims, int block = 8);

// For each of nq query points the indices of its m nearest reference points (Euclidean,
// nearest first); with `exclude_self` (query == reference) a point is not its own neighbour.
std::vector<std::vector<int>> nearest_neighbours(const std::vector<float>& query, int nq,
                                                 const std::vector<float>& reference, int nr,
                                                 int dims, int m, bool exclude_self = false);

// Distance from each point of a set to its k-th nearest other point of the set.
std::vector<double> knn_radii(const std::vector<float>& set, int n, int dims, int k);

// Share of the query points that lie within the k-NN radius of some point of `manifold`.
double manifold_share(const std::vector<float>& query, int nq, const std::vector<float>& manifold,
                      int nm, const std::vector<double>& manifold_radii, int dims);

struct PrecisionRecall {
  double precision = 0;  // share of the generated points on the real manifold
  double recall = 0;     // share of the real points on the generated manifold
};
// Kynkäänniemi et al.'s k-NN precision and recall; real_radii from knn_radii(real, …, k).
PrecisionRecall knn_precision_recall(const std::vector<float>& real, int nr,
                                     const std::vector<double>& real_radii,
                                     const std::vector<float>& generated, int ng, int dims, int k);

}  // namespace natlab
