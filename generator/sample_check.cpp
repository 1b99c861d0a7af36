// Evaluation::samples: how the motions of one sampling rule compare with the training clips and
// how the test clips do (evaluate's "samples" JSON; docs/model.md). Uses the model only through
// generator/model.hpp; the measures are motion/motion_measures.hpp's.
#include <algorithm>
#include <map>
#include <set>

#include "core/error.hpp"
#include "core/median.hpp"
#include "generator/model.hpp"
#include "generator/sample_check.hpp"
#include "motion/motion_measures.hpp"
#include "motion/representation.hpp"

namespace natlab {

namespace {

constexpr int kKnn = 3;           // Kynkäänniemi et al.'s k
constexpr int kFeatureBlock = 8;  // frames averaged per feature
constexpr int kCandidates = 8;    // feature-space neighbours whose exact distance is measured
constexpr double kCloseMm = 20;   // the memorisation threshold reported

// One set of clips (un-normalised N × T × D and normalised): features and motion measures.
struct ClipSet {
  int n = 0;
  std::vector<float> raw, features;
  std::vector<MotionMeasures> measures;
};

ClipSet make_set(const Model& model, std::vector<float> raw, double fps) {
  const auto& c = model.config();
  const std::size_t clip = static_cast<std::size_t>(c.window) * c.dims;
  ClipSet s;
  s.n = static_cast<int>(raw.size() / clip);
  const auto normalised = model.normalise(raw.data(), s.n);
  for (int i = 0; i < s.n; ++i) {
    auto f = representation_features(normalised.data() + i * clip, c.window, c.dims, kFeatureBlock);
    s.features.insert(s.features.end(), f.begin(), f.end());
    s.measures.push_back(measure_motion(decode_motion(raw.data() + i * clip, c.window, fps)));
  }
  s.raw = std::move(raw);
  return s;
}

std::vector<float> gather(const Dataset& ds, const std::vector<int>& idx) {
  std::vector<float> out;
  for (int i : idx) out.insert(out.end(), ds.clip(i), ds.clip(i) + ds.clip_floats());
  return out;
}

// The training clip nearest to each clip of `s` (exact mean joint distance in the body-local
// frame among the feature-space candidates) and that distance in mm.
void nearest_training_clips(const Model& model, const ClipSet& s, const ClipSet& train,
                            std::vector<int>& nearest, std::vector<double>& mm) {
  const auto& c = model.config();
  const std::size_t clip = static_cast<std::size_t>(c.window) * c.dims;
  const int dims = static_cast<int>(s.features.size() / std::max<std::size_t>(s.n, 1));
  auto candidates = nearest_neighbours(s.features, s.n, train.features, train.n, dims, kCandidates);
  nearest.assign(static_cast<std::size_t>(s.n), -1);
  mm.assign(static_cast<std::size_t>(s.n), 0.0);
  for (int i = 0; i < s.n; ++i) {
    const std::vector<float> a(s.raw.begin() + static_cast<std::ptrdiff_t>(i * clip),
                               s.raw.begin() + static_cast<std::ptrdiff_t>((i + 1) * clip));
    double best = -1;
    for (int j : candidates[static_cast<std::size_t>(i)]) {
      const std::vector<float> b(train.raw.begin() + static_cast<std::ptrdiff_t>(j * clip),
                                 train.raw.begin() + static_cast<std::ptrdiff_t>((j + 1) * clip));
      const double d = joint_error_mm(a, b, 1, c.window, c.dims);
      if (best < 0 || d < best) best = d, nearest[static_cast<std::size_t>(i)] = j;
    }
    mm[static_cast<std::size_t>(i)] = best;
  }
}

struct ClassKinds {
  std::set<int> gesture, walking;
  nlohmann::json standing_share = nlohmann::json::object();  // per class, of its training clips
};

// Gesture classes: at least half of their training clips stand still (the figure gestures in
// place); walking classes: "walk" in the name (walk, walk-back, walk-left, …).
ClassKinds class_kinds(const Dataset& ds, const std::vector<int>& train_labels,
                       const ClipSet& train) {
  std::map<int, std::pair<int, int>> standing;  // label → (standing, clips)
  for (int i = 0; i < train.n; ++i) {
    auto& s = standing[train_labels[static_cast<std::size_t>(i)]];
    s.first += train.measures[static_cast<std::size_t>(i)].standing;
    ++s.second;
  }
  ClassKinds k;
  for (const auto& [label, s] : standing) {
    if (2 * s.first >= s.second) k.gesture.insert(label);
    k.standing_share[ds.label_names[static_cast<std::size_t>(label)]] =
        static_cast<double>(s.first) / s.second;
  }
  for (std::size_t c = 0; c < ds.label_names.size(); ++c)
    if (ds.label_names[c].find("walk") != std::string::npos) k.walking.insert(static_cast<int>(c));
  return k;
}

nlohmann::json names_of(const Dataset& ds, const std::set<int>& labels) {
  nlohmann::json out = nlohmann::json::array();
  for (int l : labels) out.push_back(ds.label_names[static_cast<std::size_t>(l)]);
  return out;
}

// The figures of one set, classes by the label of each clip's nearest training clip.
nlohmann::json summarise(const Dataset& ds, const ClipSet& s, const std::vector<int>& labels,
                         const std::vector<double>& nearest_mm, const ClassKinds& kinds) {
  int standing = 0, moving = 0, backwards = 0;
  std::vector<double> gesture_speed, walk_speed, walk_period;
  std::map<std::string, int> counts;
  for (int i = 0; i < s.n; ++i) {
    const auto& m = s.measures[static_cast<std::size_t>(i)];
    standing += m.standing, moving += m.moving, backwards += m.backwards;
    const int label = labels[static_cast<std::size_t>(i)];
    ++counts[ds.label_names[static_cast<std::size_t>(label)]];
    if (kinds.gesture.count(label)) gesture_speed.push_back(m.root_speed_m_per_s);
    if (kinds.walking.count(label) && m.moving) {
      walk_speed.push_back(m.root_speed_m_per_s);
      walk_period.push_back(m.gait_periodicity);
    }
  }
  auto share = [](int a, int b) { return b ? static_cast<double>(a) / b : 0.0; };
  auto med = [](const std::vector<double>& v) {
    return v.empty() ? nlohmann::json() : nlohmann::json(median(v));
  };
  nlohmann::json j = {{"clips", s.n},
                      {"standing_share", share(standing, s.n)},
                      {"moving", moving},
                      {"backwards_share_of_moving", share(backwards, moving)},
                      {"gesture_clips", gesture_speed.size()},
                      {"gesture_root_speed_m_per_s", med(gesture_speed)},
                      {"walking_clips", walk_speed.size()},
                      {"walking_speed_m_per_s", med(walk_speed)},
                      {"walking_periodicity", med(walk_period)},
                      {"classes_covered", counts.size()},
                      {"class_counts", counts}};
  if (!nearest_mm.empty()) {
    int close = 0;
    for (double d : nearest_mm) close += d < kCloseMm;
    j["nearest_clip_mm"] = {{"min", *std::min_element(nearest_mm.begin(), nearest_mm.end())},
                            {"median", median(nearest_mm)},
                            {"within_20_mm", close}};
  }
  return j;
}

}  // namespace

nlohmann::json check_samples(const Model& model, const Dataset& ds, const SampleCheck& check) {
  if (check.samples <= kKnn) throw Error("the sample check needs more than 3 samples");
  const auto train_idx = ds.indices(false);
  std::vector<int> test_idx;  // the clean test clips, as Orig stimuli are drawn
  for (int i : ds.indices(true))
    if (!ds.provenance[static_cast<std::size_t>(i)].padded) test_idx.push_back(i);
  if (static_cast<int>(train_idx.size()) <= kKnn || test_idx.empty())
    throw Error("the sample check needs more than 3 training clips and an unpadded test clip");
  std::vector<int> train_labels;
  for (int i : train_idx) train_labels.push_back(ds.labels[static_cast<std::size_t>(i)]);

  const ClipSet train = make_set(model, gather(ds, train_idx), ds.fps);
  const ClipSet test = make_set(model, gather(ds, test_idx), ds.fps);
  const auto z = draw_latents(model, check.sampling, check.samples, check.seed, &ds, check.classes);
  const ClipSet gen = make_set(model, model.unnormalise(model.decode(z, check.samples)), ds.fps);
  const int dims = static_cast<int>(train.features.size() / train.n);

  const auto radii = knn_radii(train.features, train.n, dims, kKnn);
  const auto gen_pr =
      knn_precision_recall(train.features, train.n, radii, gen.features, gen.n, dims, kKnn);
  // Recall needs the k-NN radii of the test set itself: more than k test clips.
  const auto test_pr =
      test.n > kKnn
          ? knn_precision_recall(train.features, train.n, radii, test.features, test.n, dims, kKnn)
          : PrecisionRecall{
                manifold_share(test.features, test.n, train.features, train.n, radii, dims), -1};
  // Recall grows with the number of samples: also at the test set's size.
  const int m = std::min(gen.n, test.n);
  const std::vector<float> first(gen.features.begin(),
                                 gen.features.begin() + static_cast<std::ptrdiff_t>(m) * dims);
  const double gen_recall_m = m > kKnn ? manifold_share(train.features, train.n, first, m,
                                                        knn_radii(first, m, dims, kKnn), dims)
                                       : -1;

  std::vector<int> gen_near, test_near;
  std::vector<double> gen_mm, test_mm;
  nearest_training_clips(model, gen, train, gen_near, gen_mm);
  nearest_training_clips(model, test, train, test_near, test_mm);
  auto labels_of = [&](const std::vector<int>& near) {
    std::vector<int> out;
    for (int j : near) out.push_back(train_labels[static_cast<std::size_t>(j)]);
    return out;
  };
  const ClassKinds kinds = class_kinds(ds, train_labels, train);
  nlohmann::json j;
  j["gen"] = summarise(ds, gen, labels_of(gen_near), gen_mm, kinds);
  j["gen"]["precision"] = gen_pr.precision;
  j["gen"]["recall"] = gen_pr.recall;
  j["gen"]["recall_at_test_size"] =
      gen_recall_m >= 0 ? nlohmann::json(gen_recall_m) : nlohmann::json();
  j["orig"] = summarise(ds, test, labels_of(test_near), test_mm, kinds);
  j["orig"]["precision"] = test_pr.precision;
  j["orig"]["recall"] = test_pr.recall >= 0 ? nlohmann::json(test_pr.recall) : nlohmann::json();
  j["train"] = summarise(ds, train, train_labels, {}, kinds);
  const double orig_median = median(test_mm);
  int closer = 0;
  for (double d : gen_mm) closer += d < orig_median;
  j["memorisation"] = {{"orig_median_nearest_mm", orig_median},
                       {"gen_closer_than_orig_median", closer},
                       {"gen_within_20_mm", j["gen"]["nearest_clip_mm"]["within_20_mm"]}};
  const MotionMeasureOptions o;
  j["definitions"] = {
      {"feature_space",
       "the model-normalised representation (body-local joint positions, root "
       "velocities) averaged over blocks of 8 frames: 30 x 66 values per clip"},
      {"knn_k", kKnn},
      {"classes_by", "the label of the nearest training clip (mean joint distance, body-local)"},
      {"standing", "hips end < " + std::to_string(o.standing_travel_m).substr(0, 4) +
                       " m from the start and feet move < " +
                       std::to_string(o.standing_foot_speed_m_per_s).substr(0, 4) + " m/s"},
      {"moving", "hips end >= " + std::to_string(o.moving_travel_m).substr(0, 4) + " m away"},
      {"gesture_classes", names_of(ds, kinds.gesture)},
      {"training_standing_share_by_class", kinds.standing_share},
      {"walking_classes", names_of(ds, kinds.walking)}};
  j["sampling"] = check.sampling;
  j["classes"] = check.classes;
  j["samples"] = check.samples;
  j["seed"] = check.seed;
  return j;
}

}  // namespace natlab
