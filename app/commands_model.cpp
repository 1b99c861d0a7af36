// natlab train | sample | encode | interpolate | evaluate: the DGHMM (SPEC §2).
#include <algorithm>
#include <cmath>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "app/cli_options.hpp"
#include "app/commands.hpp"
#include "app/progress.hpp"
#include "core/error.hpp"
#include "core/npy.hpp"
#include "core/npz.hpp"
#include "core/output_file.hpp"
#include "core/paths.hpp"
#include "generator/model.hpp"
#include "motion/motion_io.hpp"

namespace natlab::cli {
namespace {

// SIGINT and SIGTERM ask train to stop after the current batch: it saves MODEL.last.pt (through
// its temporary file, renamed) and exits 128 + the signal.
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
extern "C" void on_stop_signal(int sig) {
  g_signal.store(sig);
  g_stop.store(true);
}

std::string or_default(const std::string& v, std::string fallback) {
  return v.empty() ? fallback : v;
}

std::string numbered(const std::string& dir, const std::string& prefix, int i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%s-%03d.npy", prefix.c_str(), i);
  return (std::filesystem::path(dir) / buf).string();
}

// Motions decoded at once: bounds the memory of sample and interpolate (a motion is 240 × 66
// floats in, 240 × 21 × 3 out), whatever the count.
constexpr int kDecodeChunk = 64;
constexpr int kMaxInterpolationSteps = 1000;

// Decodes latents (n × latent) to global motions and writes PREFIX-000.npy …, the latents and a
// manifest into `dir`, each under a temporary name renamed at the end, the manifest last.
// `folder` says what the folder held: with --force into the folder of an earlier sample or
// interpolation, the files its manifest names (and their videos and stills) are removed first,
// and only those, inside the folder. Returns the file names.
std::vector<std::string> write_motions(const Model& model, const std::vector<float>& latents, int n,
                                       const std::string& dir, const std::string& prefix,
                                       nlohmann::json manifest,
                                       const std::vector<output::Input>& inputs,
                                       const output::OutputFolder& folder) {
  namespace fs = std::filesystem;
  const auto& c = model.config();
  const std::string latents_path = (fs::path(dir) / "latents.npy").string(),
                    manifest_path = (fs::path(dir) / "manifest.json").string();
  for (const auto& p : {latents_path, manifest_path, numbered(dir, prefix, 0)})
    output::check_output_file(p, inputs, "--out");
  if (folder.format == "natlab-motions") {
    std::ifstream in(fs::path(dir) / "manifest.json");
    nlohmann::json old = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
    std::vector<std::string> names;
    if (old.is_object() && old.contains("files") && old["files"].is_array())
      for (const auto& f : old["files"])
        if (f.is_string()) {
          fs::path p(f.get<std::string>());
          names.push_back(p.string());
          for (const char* ext : {".mp4", ".png"})
            names.push_back(fs::path(p).replace_extension(ext).string());
        }
    if (old.is_object() && old.contains("latents") && old["latents"].is_string())
      names.push_back(old["latents"].get<std::string>());
    output::remove_inside(dir, "manifest.json");
    for (const auto& name : names)
      if (name.ends_with(".npy") || name.ends_with(".mp4") || name.ends_with(".png"))
        output::remove_inside(dir, name);
  }
  std::vector<std::string> files;
  const std::size_t l = static_cast<std::size_t>(c.latent),
                    per = static_cast<std::size_t>(c.window) * static_cast<std::size_t>(c.dims);
  for (int first = 0; first < n; first += kDecodeChunk) {
    const int count = std::min(kDecodeChunk, n - first);
    std::vector<float> z(latents.begin() + static_cast<std::ptrdiff_t>(first * l),
                         latents.begin() + static_cast<std::ptrdiff_t>((first + count) * l));
    auto clips = model.unnormalise(model.decode(z, count));
    for (int k = 0; k < count; ++k) {
      Motion m = decode_motion(clips.data() + static_cast<std::size_t>(k) * per, c.window,
                               model.fps(), RootState{});
      std::string path = numbered(dir, prefix, first + k);
      output::check_output_file(path, inputs, "--out");
      output::write_atomically(path, [&](const std::string& tmp) { save_motion_npy(tmp, m); });
      files.push_back(fs::path(path).filename().string());
    }
  }
  output::write_atomically(latents_path, [&](const std::string& tmp) {
    npy::save(tmp, npy::make_f32({n, c.latent}, latents));
  });
  manifest["format"] = "natlab-motions";
  manifest["version"] = 1;
  manifest["fps"] = model.fps();
  manifest["frames"] = c.window;
  manifest["joints"] = model.skeleton().names;
  manifest["files"] = files;
  manifest["latents"] = "latents.npy";
  output::write_text_atomically(manifest_path, manifest.dump(2) + "\n");
  return files;
}

// --classes walk,run (or repeated): only these classes, with the mixture prior.
void add_classes_option(CLI::App* cmd, std::vector<std::string>& classes) {
  cmd->add_option("--classes", classes,
                  "with --sampling mixture: draw only from these classes of the training clips "
                  "(comma-separated)")
      ->delimiter(',');
}

int clip_index(const Dataset& ds, int i, const char* what) {
  if (i < 0 || i >= ds.size())
    throw Error(std::string(what) + ": clip " + std::to_string(i) + " out of range (dataset has " +
                std::to_string(ds.size()) + " clips)");
  return i;
}

}  // namespace

void add_model_commands(CLI::App& app) {
  // ------------------------------------------------------------------ train
  struct TrainArgs {
    std::string dataset, out, resume;
    TrainConfig train;
    ModelConfig model;
  };
  auto ta = std::make_shared<TrainArgs>();
  auto* train_cmd = app.add_subcommand("train",
                                       "Train the DGHMM VAE on a dataset's training split (with "
                                       "time-reversed copies). Writes MODEL (the snapshot "
                                       "with the lowest test reconstruction error once α has "
                                       "finished annealing), MODEL.last.pt (for --resume) "
                                       "and MODEL.log.csv, each under a temporary name renamed at "
                                       "the end (none may be an input). Ctrl-C or SIGTERM "
                                       "saves MODEL.last.pt and exits 130 or 143.");
  train_cmd->add_option("--dataset,-d", ta->dataset,
                        "dataset .npz (default: the shipped Bandai Namco dataset)");
  train_cmd->add_option("--out,-o", ta->out, "model file to write (.pt)")->required();
  train_cmd
      ->add_option("--epochs", ta->train.epochs,
                   "total epochs (a resumed run trains until this count)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  add_seed_option(train_cmd, ta->train.seed,
                  "seed of initialisation, shuffling and noise (0..2^64-1)")
      ->capture_default_str();
  train_cmd->add_option(
      "--resume", ta->resume,
      "continue the run saved in this file (usually MODEL.last.pt) exactly; its config wins");
  auto* init_option =
      train_cmd
          ->add_option("--init", ta->train.init_from,
                       "start from this model's weights, architecture and normalisation with a "
                       "fresh optimiser, schedule and log (a warm restart); model options may "
                       "not be given with it")
          ->excludes(train_cmd->get_option("--resume"));
  train_cmd->add_option("--batch", ta->train.batch, "clips per batch")
      ->capture_default_str()
      ->check(CLI::Range(2, 100000));
  train_cmd->add_option("--lr", ta->train.learning_rate, "Adam learning rate")
      ->capture_default_str();
  train_cmd
      ->add_option("--lr-schedule", ta->train.lr_schedule,
                   "constant, or cosine (decays to 0 over --epochs)")
      ->capture_default_str()
      ->check(CLI::IsMember({"constant", "cosine"}));
  train_cmd
      ->add_option("--clip-grad", ta->train.clip_grad,
                   "largest global gradient norm per batch (0: off)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  train_cmd->add_option("--weight-decay", ta->train.weight_decay, "L2 weight penalty λ")
      ->capture_default_str();
  train_cmd->add_option("--warmup", ta->train.alpha.warmup, "epochs with α = 0")
      ->capture_default_str();
  train_cmd
      ->add_option("--ramp", ta->train.alpha.ramp,
                   "epochs over which α rises linearly to --alpha-max")
      ->capture_default_str();
  train_cmd->add_option("--alpha-max", ta->train.alpha.alpha_max, "final KL weight α")
      ->capture_default_str();
  train_cmd->add_option("--latent", ta->model.latent, "latent size")->capture_default_str();
  train_cmd->add_option("--channels", ta->model.channels, "encoder channel widths (3)")
      ->expected(3)
      ->capture_default_str();
  train_cmd
      ->add_option("--final-channels", ta->model.final_channels,
                   "width before the final convolution")
      ->capture_default_str();
  train_cmd
      ->add_option("--noise", ta->model.input_noise,
                   "std of the additive input noise (normalised units)")
      ->capture_default_str();
  train_cmd
      ->add_option("--upsample", ta->model.upsample,
                   "decoder up-sampling: transposed (the thesis) or linear (interpolate, then a k3 "
                   "convolution)")
      ->capture_default_str()
      ->check(CLI::IsMember({"transposed", "linear"}));
  train_cmd
      ->add_option("--velocity-weight", ta->model.velocity_weight,
                   "weight of an L2 loss on frame-to-frame differences (0: the thesis's loss)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  train_cmd->add_flag("!--no-augment", ta->train.augment, "do not add time-reversed copies");
  train_cmd->add_flag("!--no-mirror", ta->train.mirror, "do not add left-right mirrored copies");
  train_cmd->add_option("--threads", ta->train.threads, "torch threads (default: all cores)");
  // With --init the network is the file's: an architecture or loss option would be ignored
  // silently, so it is refused instead.
  for (const char* name :
       {"--latent", "--channels", "--final-channels", "--noise", "--upsample", "--velocity-weight"})
    init_option->excludes(train_cmd->get_option(name));
  train_cmd->callback([ta] {
    const std::string dataset_path = or_default(ta->dataset, paths::default_dataset());
    // Outputs never destroy inputs: the model, checkpoint and log are none of the inputs and no
    // device, fifo or folder. The checkpoint may be the --resume file (it is read first).
    const std::vector<output::Input> data_in{{"--dataset", dataset_path}};
    std::vector<output::Input> all_in = data_in;
    if (!ta->resume.empty()) all_in.push_back({"--resume", ta->resume});
    if (!ta->train.init_from.empty()) {
      all_in.push_back({"--init", ta->train.init_from});
    }
    output::check_output_file(ta->out, all_in, "--out");
    output::check_output_file(last_path(ta->out), data_in, "the checkpoint");
    output::check_output_file(log_path(ta->out), all_in, "the training log");
    // Temporary files of an earlier train killed while it saved (OUT.tmp-PID of a dead PID).
    for (const auto& f : {ta->out, last_path(ta->out), log_path(ta->out), ta->resume})
      if (!f.empty()) output::remove_stale_temps(f);
    Dataset ds = load_dataset(dataset_path);
    ta->model.window = ds.window;
    ta->model.dims = ds.dims;
    const bool tty = isatty(STDERR_FILENO) != 0;
    long total = 0;
    int batches = 0, epochs_left = ta->train.epochs;
    ProgressBar* bar = nullptr;
    std::unique_ptr<ProgressBar> bar_owner;
    std::string last_epoch;
    TrainCallbacks cb;
    cb.stop = &g_stop;
    cb.on_batch = [&](int epoch, int b, int nb, double loss, double alpha) {
      if (!bar) {
        batches = nb;
        epochs_left = ta->train.epochs - epoch;
        total = static_cast<long>(epochs_left) * nb;
        bar_owner = std::make_unique<ProgressBar>("training", total);
        bar = bar_owner.get();
        bar->update(b - 1);
      }
      char detail[160];
      std::snprintf(detail, sizeof detail, "epoch %d/%d  loss %.1f  α %.3f  %s", epoch + 1,
                    ta->train.epochs, loss, alpha, last_epoch.c_str());
      long done = static_cast<long>(epoch - (ta->train.epochs - epochs_left)) * batches + b;
      bar->update(done, detail);
    };
    const bool has_test = std::find(ds.is_test.begin(), ds.is_test.end(), true) != ds.is_test.end();
    cb.on_epoch = [&, has_test](const EpochStats& s) {
      char test[120];
      if (has_test)
        std::snprintf(test, sizeof test, "test %.4f (%.1f mm)  test kl %.1f", s.test_recon_mse,
                      s.test_recon_mm, s.test_kl);
      else
        std::snprintf(test, sizeof test, "no test clips");
      last_epoch = test;
      if (!tty) {
        std::printf("epoch %d  α %.3f  loss %.1f  recon %.1f  kl %.1f  %s  %.1fs%s\n", s.epoch,
                    s.alpha, s.train_loss, s.train_recon, s.train_kl, test, s.seconds,
                    s.best ? "  *" : "");
        std::fflush(stdout);
      }
    };
    auto previous_int = std::signal(SIGINT, on_stop_signal);
    auto previous_term = std::signal(SIGTERM, on_stop_signal);
    auto restore = [&] {
      std::signal(SIGINT, previous_int);
      std::signal(SIGTERM, previous_term);
    };
    TrainResult r;
    try {
      r = train(ds, ta->model, ta->train, ta->out, ta->resume, cb);
    } catch (...) {
      restore();
      throw;
    }
    restore();
    if (bar) bar->finish(last_epoch);
    const std::string best = std::isfinite(r.best_test_recon_mse)
                                 ? "best test recon " + std::to_string(r.best_test_recon_mse) +
                                       " (epoch " + std::to_string(r.best_epoch) + ")"
                                 : std::string("no test clips: the last epoch's model was kept");
    std::printf("%s after epoch %d in %.0f s; %s; wrote %s, %s, %s\n",
                r.interrupted ? "interrupted" : "finished", r.epochs_done, r.seconds, best.c_str(),
                ta->out.c_str(), last_path(ta->out).c_str(), log_path(ta->out).c_str());
    if (r.interrupted) throw CLI::RuntimeError(128 + (g_signal.load() ? g_signal.load() : SIGINT));
    if (r.epochs_done > 0 && !ds.indices(false).empty()) {
      // The mixture prior belongs to the kept snapshot's weights: fitted once, at the end.
      Model best = Model::load(ta->out);
      best.set_latent_prior(fit_mixture_prior(best, ds));
      best.save(ta->out);
      std::printf("fitted the mixture prior (%d components) into %s\n",
                  best.latent_prior()->summary()["components"].get<int>(), ta->out.c_str());
    }
  });

  // ------------------------------------------------------------------ sample
  struct SampleArgs {
    std::string model, out;
    int n = 15;
    std::uint64_t seed = 1;
    std::string sampling = "prior", dataset;
    std::vector<std::string> classes;
    int threads = 0;
    bool force = false;
  };
  auto sa = std::make_shared<SampleArgs>();
  auto* sample = app.add_subcommand(
      "sample",
      "Draw motions from the model: z ~ N(0, I), decode, un-normalise, integrate to global joint "
      "positions. Writes "
      "DIR/sample-000.npy … (frames × 21 × 3 float32, metres, 60 fps), DIR/latents.npy and "
      "DIR/manifest.json. DIR must "
      "be new or empty (or --force); a stimulus set's folder is always refused.");
  sample->add_option("--model,-m", sa->model, "model file (default: the shipped model)");
  sample->add_option("--n,-n", sa->n, "number of motions")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  add_seed_option(sample, sa->seed, "seed of the latent draws (0..2^64-1)")->capture_default_str();
  sample
      ->add_option("--sampling", sa->sampling,
                   "prior: z ~ N(0, I) (the thesis); aggregate: z from a Gaussian fitted to the "
                   "training clips' latent means; mixture: the model's fitted mixture prior "
                   "(natlab prior fit)")
      ->capture_default_str()
      ->check(CLI::IsMember({"prior", "aggregate", "mixture"}));
  add_classes_option(sample, sa->classes);
  sample->add_option("--threads", sa->threads, "torch threads (default: all cores)")
      ->check(CLI::Range(0, 1024));
  sample->add_option("--dataset,-d", sa->dataset,
                     "with --sampling aggregate: the training dataset (default: the shipped one)");
  sample->add_option("--out,-o", sa->out, "output directory (new or empty)")->required();
  sample->add_flag("--force", sa->force,
                   "write into a folder that is not empty (an earlier sample's files are replaced; "
                   "other files stay)");
  sample->callback([sa] {
    std::string path = or_default(sa->model, paths::default_model());
    std::vector<output::Input> inputs{{"--model", path}};
    if (sa->sampling == "aggregate")
      inputs.push_back({"--dataset", or_default(sa->dataset, paths::default_dataset())});
    output::check_output_folder(sa->out, sa->force, "sample", output::StimulusSetFolder::never,
                                inputs);
    set_model_threads(sa->threads);
    Model model = Model::load(path);
    std::optional<Dataset> ds;
    if (sa->sampling == "aggregate")
      ds = load_dataset(or_default(sa->dataset, paths::default_dataset()));
    auto z = draw_latents(model, sa->sampling, sa->n, sa->seed, ds ? &*ds : nullptr, sa->classes);
    auto folder = output::prepare_output_folder(sa->out, sa->force, "sample",
                                                output::StimulusSetFolder::never, inputs);
    write_motions(model, z, sa->n, sa->out, "sample",
                  {{"model", path},
                   {"seed", sa->seed},
                   {"kind", "sample"},
                   {"sampling", sa->sampling},
                   {"classes", sa->classes}},
                  inputs, folder);
    std::cout << "wrote " << sa->n << " motions to " << sa->out << "\n";
  });

  // ------------------------------------------------------------------ encode
  struct EncodeArgs {
    std::string model, dataset, out;
  };
  auto ea = std::make_shared<EncodeArgs>();
  auto* encode_cmd = app.add_subcommand("encode",
                                        "Encode every clip of a dataset: writes an .npz with mu, "
                                        "logvar (N × latent), labels and split");
  encode_cmd->add_option("--model,-m", ea->model, "model file (default: the shipped model)");
  encode_cmd->add_option("--dataset,-d", ea->dataset,
                         "dataset .npz (default: the shipped dataset)");
  encode_cmd->add_option("--out,-o", ea->out, "output .npz (not the model or dataset)")->required();
  encode_cmd->callback([ea] {
    const std::string mpath = or_default(ea->model, paths::default_model()),
                      dpath = or_default(ea->dataset, paths::default_dataset());
    output::check_output_file(ea->out, {{"--model", mpath}, {"--dataset", dpath}});
    Model model = Model::load(mpath);
    Dataset ds = load_dataset(dpath);
    model.check_compatible(ds);
    std::vector<float> mu, lv;
    model.encode(model.normalise(ds.clips.data(), ds.size()), ds.size(), mu, lv);
    npz::Archive a;
    const int l = model.config().latent;
    a.arrays["mu"] = npy::make_f32({ds.size(), l}, mu);
    a.arrays["logvar"] = npy::make_f32({ds.size(), l}, lv);
    a.arrays["labels"] = npy::make_i32({ds.size()}, ds.labels);
    a.arrays["split"] = npy::make(npy::DType::u8, {ds.size()}, ds.is_test.data());
    a.text_members["meta.json"] = nlohmann::json{
        {"format", "natlab-latents"},
        {"version", 1},
        {"label_names", ds.label_names},
        {"dataset_fingerprint",
         ds.fingerprint()}}.dump();
    npz::save(ea->out, a, true);  // to OUT.partial, renamed
    std::cout << "wrote " << ds.size() << " latent codes to " << ea->out << "\n";
  });

  // ------------------------------------------------------------------ interpolate
  struct InterpArgs {
    std::string model, dataset, out;
    int a = -1, b = -1, steps = 5;
    bool force = false;
  };
  auto ia = std::make_shared<InterpArgs>();
  auto* interp = app.add_subcommand("interpolate",
                                    "Blend two dataset clips on the latent manifold: z = (1 − "
                                    "a)·z₁ + a·z₂ for K evenly spaced a in [0, 1]; "
                                    "writes DIR/step-000.npy …, DIR/latents.npy and "
                                    "DIR/manifest.json. DIR must be new or empty (or --force); a "
                                    "stimulus set's folder is always refused.");
  interp->add_option("--model,-m", ia->model, "model file (default: the shipped model)");
  interp->add_option("--dataset,-d", ia->dataset,
                     "dataset the clip indices refer to (default: the shipped one)");
  interp->add_option("--a", ia->a, "index of the first clip in the dataset")->required();
  interp->add_option("--b", ia->b, "index of the second clip in the dataset")->required();
  interp->add_option("--steps,-k", ia->steps, "number of blends including both ends (2..1000)")
      ->capture_default_str();
  interp->add_option("--out,-o", ia->out, "output directory (new or empty)")->required();
  interp->add_flag("--force", ia->force,
                   "write into a folder that is not empty (an earlier interpolation's files are "
                   "replaced; other files stay)");
  interp->callback([ia] {
    if (ia->steps < 2 || ia->steps > kMaxInterpolationSteps)
      throw Error("--steps " + std::to_string(ia->steps) + ": give 2.." +
                  std::to_string(kMaxInterpolationSteps) +
                  " blends (both ends included; each blend is a motion file)");
    std::string mpath = or_default(ia->model, paths::default_model());
    const std::string dpath = or_default(ia->dataset, paths::default_dataset());
    const std::vector<output::Input> inputs{{"--model", mpath}, {"--dataset", dpath}};
    output::check_output_folder(ia->out, ia->force, "interpolate", output::StimulusSetFolder::never,
                                inputs);
    Model model = Model::load(mpath);
    Dataset ds = load_dataset(dpath);
    model.check_compatible(ds);
    const int a = clip_index(ds, ia->a, "--a"), b = clip_index(ds, ia->b, "--b");
    const std::size_t cf = ds.clip_floats();
    std::vector<float> two(ds.clip(a), ds.clip(a) + cf);
    two.insert(two.end(), ds.clip(b), ds.clip(b) + cf);
    std::vector<float> mu, lv;
    model.encode(model.normalise(two.data(), 2), 2, mu, lv);
    const std::size_t l = static_cast<std::size_t>(model.config().latent);
    std::vector<float> z;
    std::vector<double> weights;
    for (int k = 0; k < ia->steps; ++k) {
      double w = static_cast<double>(k) / (ia->steps - 1);
      weights.push_back(w);
      for (std::size_t j = 0; j < l; ++j)
        z.push_back(static_cast<float>((1 - w) * mu[j] + w * mu[l + j]));
    }
    auto folder = output::prepare_output_folder(ia->out, ia->force, "interpolate",
                                                output::StimulusSetFolder::never, inputs);
    write_motions(
        model, z, ia->steps, ia->out, "step",
        {{"model", mpath}, {"kind", "interpolation"}, {"a", a}, {"b", b}, {"weights", weights}},
        inputs, folder);
    std::cout << "wrote " << ia->steps << " blends of clips " << a << " and " << b << " to "
              << ia->out << "\n";
  });

  // ------------------------------------------------------------------ evaluate
  struct EvalArgs {
    std::string model, dataset;
    int k = 1, threads = 0;
    bool all_clips = false;
    SampleCheck check;
  };
  auto va = std::make_shared<EvalArgs>();
  auto* eval = app.add_subcommand("evaluate",
                                  "Print, as JSON, the test-set reconstruction error (normalised "
                                  "and in mm), KL, and k-NN accuracy of the test "
                                  "latent means against the training means, with chance levels");
  eval->add_option("--model,-m", va->model, "model file (default: the shipped model)");
  eval->add_option("--dataset,-d", va->dataset, "dataset .npz (default: the shipped dataset)");
  eval->add_option("--k", va->k, "neighbours for k-NN")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  eval->add_flag("--all-clips", va->all_clips,
                 "reconstruct every clip of the dataset, not only its test split (e.g. takes from "
                 "another rig); "
                 "prints reconstruction figures only");
  eval->add_option(
          "--sampling", va->check.sampling,
          "the sampling rule whose samples 'samples' measures: prior, aggregate or mixture")
      ->capture_default_str()
      ->check(CLI::IsMember({"prior", "aggregate", "mixture"}));
  add_classes_option(eval, va->check.classes);
  eval->add_option("--samples", va->check.samples, "motions drawn for 'samples'")
      ->capture_default_str()
      ->check(CLI::Range(4, 100000));
  add_seed_option(eval, va->check.seed, "seed of the draws for 'samples'")->capture_default_str();
  eval->add_option("--threads", va->threads, "torch threads (default: all cores)")
      ->check(CLI::Range(0, 1024));
  eval->callback([va] {
    std::string mpath = or_default(va->model, paths::default_model());
    std::string dpath = or_default(va->dataset, paths::default_dataset());
    Model model = Model::load(mpath);
    Dataset ds = load_dataset(dpath);
    if (va->all_clips) ds.is_test.assign(ds.is_test.size(), 1);
    set_model_threads(va->threads);
    auto ev = evaluate(model, ds, va->k, va->check);
    auto j = ev.to_json();
    j["model"] = mpath;
    j["dataset"] = dpath;
    j["parameters"] = model.parameter_count();
    j["epoch"] = model.info().value("epoch", 0);
    j["dataset_matches_training"] =
        model.info().value("dataset_fingerprint", std::string()) == ds.fingerprint();
    std::cout << j.dump(2) << "\n";
  });

  // ------------------------------------------------------------------ prior fit
  struct PriorArgs {
    std::string model, dataset, out;
    MixtureOptions options;
    int threads = 0;
  };
  auto pa = std::make_shared<PriorArgs>();
  auto* prior = app.add_subcommand(
      "prior",
      "The model's mixture prior (--sampling mixture, [stimuli.gen] sampling = \"mixture\")");
  prior->require_subcommand(1);
  auto* fit = prior->add_subcommand(
      "fit",
      "Encode every training clip of the dataset and fit a Gaussian mixture to the posterior "
      "means, one per class (EM, k-means++ start, components by BIC); store it in MODEL (the "
      "weights stay as they are) or, with --out, in a copy. Prints a JSON summary with the "
      "mean log-likelihood of the training and test clips' means.");
  fit->add_option("model", pa->model, "model file")->required();
  fit->add_option("--dataset,-d", pa->dataset,
                  "the model's training dataset (default: the shipped one)");
  fit->add_option("--out,-o", pa->out, "write the model with its prior here instead of into MODEL");
  fit->add_option("--covariance", pa->options.covariance, "full (the default) or diag")
      ->capture_default_str()
      ->check(CLI::IsMember({"diag", "full"}));
  fit->add_option("--max-components", pa->options.max_components,
                  "BIC chooses among 1..N per class")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  add_seed_option(fit, pa->options.seed, "seed of the k-means++ starts")->capture_default_str();
  fit->add_option("--threads", pa->threads, "torch threads (default: all cores)")
      ->check(CLI::Range(0, 1024));
  fit->callback([pa] {
    const std::string dpath = or_default(pa->dataset, paths::default_dataset());
    const std::string out = or_default(pa->out, pa->model);
    if (!pa->out.empty())
      output::check_output_file(out, {{"model", pa->model}, {"--dataset", dpath}});
    set_model_threads(pa->threads);
    Model model = Model::load(pa->model);
    Dataset ds = load_dataset(dpath);
    LatentPrior fitted = fit_mixture_prior(model, ds, pa->options);
    auto summary = fitted.summary();
    summary["log_likelihood_per_clip"] = mixture_log_likelihoods(model, ds, fitted);
    model.set_latent_prior(std::move(fitted));
    model.save(out);
    summary["model"] = out;
    std::cout << summary.dump(2) << "\n";
  });
}

}  // namespace natlab::cli
