// natlab figure latent | trajectory: the model's figures (docs/model.md, "Figures"). They run a
// model, so natlab-model runs them; natlab-study's `figure` hands them over (commands_render.cpp).
// The figures themselves are drawn by analysis/model_figures.hpp from plain numbers.
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "analysis/format.hpp"
#include "analysis/model_figures.hpp"
#include "app/commands.hpp"
#include "app/figure_commands.hpp"
#include "core/error.hpp"
#include "core/output_file.hpp"
#include "core/paths.hpp"
#include "generator/model.hpp"
#include "motion/representation.hpp"

namespace natlab::cli {
namespace {

namespace fs = std::filesystem;

constexpr int kChunk = 256;  // clips through the network at once: bounds the memory

std::string or_default(const std::string& v, std::string fallback) {
  return v.empty() ? fallback : v;
}

void check_figure_path(const std::string& out) {
  if (!out.ends_with(".png") && !out.ends_with(".svg"))
    throw Error("figure file must end in .png or .svg: " + out);
}

// What both model figures read: the model and dataset (defaults where not given), checked
// against each other, once the output path is known to be neither of them.
struct FigureInputs {
  std::string model_path, dataset_path;
  Model model;
  Dataset dataset;
};

FigureInputs load_figure_inputs(const std::string& model, const std::string& dataset,
                                const std::string& out) {
  check_figure_path(out);
  const std::string mpath = or_default(model, paths::default_model()),
                    dpath = or_default(dataset, paths::default_dataset());
  output::check_output_file(out, {{"--model", mpath}, {"--dataset", dpath}});
  FigureInputs in{mpath, dpath, Model::load(mpath), load_dataset(dpath)};
  in.model.check_compatible(in.dataset);
  return in;
}

// The latent means of normalised clips (n × T × D), chunk by chunk.
std::vector<float> latent_means(const Model& model, const std::vector<float>& clips, int n) {
  const std::size_t per = static_cast<std::size_t>(model.config().window) * model.config().dims;
  std::vector<float> out;
  for (int first = 0; first < n; first += kChunk) {
    const int count = std::min(kChunk, n - first);
    std::vector<float> part(clips.begin() + static_cast<std::ptrdiff_t>(first * per),
                            clips.begin() + static_cast<std::ptrdiff_t>((first + count) * per));
    std::vector<float> mu, logvar;
    model.encode(part, count, mu, logvar);
    out.insert(out.end(), mu.begin(), mu.end());
  }
  return out;
}

std::vector<float> decoded(const Model& model, const std::vector<float>& z, int n) {
  const std::size_t l = static_cast<std::size_t>(model.config().latent);
  std::vector<float> out;
  for (int first = 0; first < n; first += kChunk) {
    const int count = std::min(kChunk, n - first);
    std::vector<float> part(z.begin() + static_cast<std::ptrdiff_t>(first * l),
                            z.begin() + static_cast<std::ptrdiff_t>((first + count) * l));
    const std::vector<float> clips = model.decode(part, count);
    out.insert(out.end(), clips.begin(), clips.end());
  }
  return out;
}

std::vector<float> test_clips(const Dataset& ds, const std::vector<int>& idx) {
  std::vector<float> out;
  out.reserve(idx.size() * ds.clip_floats());
  for (int i : idx) out.insert(out.end(), ds.clip(i), ds.clip(i) + ds.clip_floats());
  return out;
}

struct LatentArgs {
  std::string model, dataset, method = "both", gen = "reencoded", out;
  int samples = 200;
  std::uint64_t seed = 1;
  double perplexity = 30;
  double png_scale = 3;
};

void run_latent(const LatentArgs& a) {
  const FigureInputs in = load_figure_inputs(a.model, a.dataset, a.out);
  const std::string &mpath = in.model_path, &dpath = in.dataset_path;
  const Model& model = in.model;
  const Dataset& ds = in.dataset;
  const std::vector<int> idx = ds.indices(true);
  const int n = static_cast<int>(idx.size()), m = a.samples;
  if (n < 4)
    throw Error(dpath + ": the latent figure needs at least 4 test clips, not " +
                std::to_string(n));
  if (a.method != "pca" && n + m > analysis::max_tsne_points)
    throw Error("t-SNE maps at most " + std::to_string(analysis::max_tsne_points) +
                " points: " + std::to_string(n) + " test clips + " + std::to_string(m) +
                " samples; pass fewer --samples or --method pca");
  analysis::LatentPoints p;
  p.latent = model.config().latent;
  const std::vector<float> mu =
      latent_means(model, model.normalise(test_clips(ds, idx).data(), n), n);
  p.test.assign(mu.begin(), mu.end());
  for (int i : idx) p.labels.push_back(ds.labels[static_cast<std::size_t>(i)]);
  p.label_names = ds.label_names;
  std::vector<float> z = model.sample_latents(m, a.seed);
  if (m > 0 && a.gen == "reencoded") z = latent_means(model, decoded(model, z, m), m);
  p.gen.assign(z.begin(), z.end());
  p.gen_label = a.gen == "reencoded" ? "Gen (re-encoded)" : "Gen (z ~ N(0, I))";
  analysis::TsneOptions o;
  o.perplexity = a.perplexity;
  o.seed = a.seed;
  const std::string title = fs::path(mpath).filename().string() + ": latent means of " +
                            std::to_string(n) + " test clips" +
                            (m > 0 ? " and " + std::to_string(m) + " Gen samples" : "");
  const auto spec = analysis::latent_figure(p, a.method, o, title);
  output::write_atomically(
      a.out, [&](const std::string& tmp) { analysis::write_panels(spec, tmp, a.png_scale); },
      /*keep_extension=*/true);
  std::cout << "wrote " << a.out << "\n";
}

struct TrajectoryArgs {
  std::string model, dataset, joints = "LeftHand,RightFoot", frame = "local", out;
  int clip = 0;
  double png_scale = 3;
};

std::vector<int> joint_indices(const Skeleton& skeleton, const std::string& list) {
  std::vector<int> out;
  std::stringstream ss(list);
  std::string name;
  while (std::getline(ss, name, ',')) {
    const int j = skeleton.index_of(name);
    if (j < 0) {
      std::string names;
      for (const auto& s : skeleton.names) names += (names.empty() ? "" : ", ") + s;
      throw Error("--joints: unknown joint '" + name + "' (joints: " + names + ")");
    }
    out.push_back(j);
  }
  if (out.empty()) throw Error("--joints: name at least one joint");
  return out;
}

// Joint j of a clip (T × D, un-normalised): body-local positions from the representation, or
// global ones decoded from the clip's start on the floor.
std::vector<double> joint_track(const float* clip, int window, int dims, int j, bool global,
                                double fps, const RootState& start) {
  std::vector<double> out;
  if (global) {
    const Motion motion = decode_motion(clip, window, fps, start);
    for (int f = 0; f < window; ++f)
      for (int c = 0; c < 3; ++c)
        out.push_back(motion.xyz[(static_cast<std::size_t>(f) * motion.joints + j) * 3 + c]);
  } else {
    for (int f = 0; f < window; ++f)
      for (int c = 0; c < 3; ++c)
        out.push_back(clip[static_cast<std::size_t>(f) * dims + 3 * j + c]);
  }
  return out;
}

void run_trajectory(const TrajectoryArgs& a) {
  const FigureInputs in = load_figure_inputs(a.model, a.dataset, a.out);
  const std::string &mpath = in.model_path, &dpath = in.dataset_path;
  const Model& model = in.model;
  const Dataset& ds = in.dataset;
  const std::vector<int> joints = joint_indices(ds.skeleton, a.joints);
  const std::vector<int> idx = ds.indices(true);
  if (a.clip < 0 || a.clip >= static_cast<int>(idx.size()))
    throw Error("--clip " + std::to_string(a.clip) + " out of range: " + dpath + " has " +
                std::to_string(idx.size()) + " test clips" +
                (idx.empty() ? "" : " (0 to " + std::to_string(idx.size() - 1) + ")"));
  const int k = idx[static_cast<std::size_t>(a.clip)], window = ds.window, dims = ds.dims;
  const std::vector<float> original(ds.clip(k), ds.clip(k) + ds.clip_floats());
  const std::vector<float> recon = model.unnormalise(
      decoded(model, latent_means(model, model.normalise(original.data(), 1), 1), 1));
  const bool global = a.frame == "global";
  std::vector<analysis::JointTrack> tracks;
  for (int j : joints)
    tracks.push_back({ds.skeleton.names[static_cast<std::size_t>(j)],
                      joint_track(original.data(), window, dims, j, global, ds.fps, ds.origin(k)),
                      joint_track(recon.data(), window, dims, j, global, ds.fps, ds.origin(k))});
  const double error = joint_error_mm(original, recon, 1, window, dims);
  const std::string title = fs::path(mpath).filename().string() + ": test clip " +
                            std::to_string(a.clip) + " (dataset clip " + std::to_string(k) + ", " +
                            ds.label_names[static_cast<std::size_t>(ds.labels[k])] +
                            ") and its reconstruction, mean joint error " +
                            analysis::format_fixed(error, 1) + " mm";
  const auto spec =
      analysis::trajectory_figure(tracks, ds.fps, global ? "global" : "body-local", title);
  output::write_atomically(
      a.out, [&](const std::string& tmp) { analysis::write_panels(spec, tmp, a.png_scale); },
      /*keep_extension=*/true);
  std::cout << "wrote " << a.out << "\n";
}

}  // namespace

void add_model_figure_commands(CLI::App& app) {
  auto* figure = app.add_subcommand("figure", "The model's figures (natlab-study draws the rest)");
  figure->require_subcommand(1);

  auto la = std::make_shared<LatentArgs>();
  auto* latent = figure->add_subcommand("latent", model_figure_commands[0].description);
  latent->add_option("--model,-m", la->model, "model file (default: the shipped model)");
  latent->add_option("--dataset,-d", la->dataset, "dataset .npz (default: the shipped dataset)");
  latent->add_option("--method", la->method, "pca, tsne or both (two panels)")
      ->check(CLI::IsMember({"pca", "tsne", "both"}));
  latent->add_option("--samples", la->samples, "Gen samples drawn from the prior (0: none)")
      ->check(CLI::Range(0, analysis::max_tsne_points));
  latent
      ->add_option("--gen", la->gen,
                   "reencoded: each z ~ N(0, I) decoded and encoded again (its latent mean, "
                   "comparable with the test clips' means); drawn: the z themselves")
      ->check(CLI::IsMember({"reencoded", "drawn"}));
  latent->add_option("--seed", la->seed, "seed of the prior samples and of t-SNE's start");
  latent
      ->add_option("--perplexity", la->perplexity,
                   "t-SNE perplexity (at most a third of the points)")
      ->check(CLI::PositiveNumber);
  latent->add_option("--out,-o", la->out, "output FILE.png or FILE.svg")->required();
  add_png_scale_option(latent, la->png_scale);
  latent->callback([la] { run_latent(*la); });

  auto ta = std::make_shared<TrajectoryArgs>();
  auto* traj = figure->add_subcommand("trajectory", model_figure_commands[1].description);
  traj->add_option("--model,-m", ta->model, "model file (default: the shipped model)");
  traj->add_option("--dataset,-d", ta->dataset, "dataset .npz (default: the shipped dataset)");
  traj->add_option("--clip", ta->clip, "index among the dataset's test clips (0, 1, …)")
      ->required();
  traj->add_option("--joints", ta->joints,
                   "comma-separated joint names (default: LeftHand,RightFoot)");
  traj->add_option("--frame", ta->frame,
                   "local: body-local positions, as the model sees them (default); global: "
                   "decoded onto the floor from the clip's start, root drift included")
      ->check(CLI::IsMember({"local", "global"}));
  traj->add_option("--out,-o", ta->out, "output FILE.png or FILE.svg")->required();
  add_png_scale_option(traj, ta->png_scale);
  traj->callback([ta] { run_trajectory(*ta); });
}

}  // namespace natlab::cli
