// DGHMM benchmark: training throughput (clips/s, forward + backward + Adam step, batch 256, the
// default architecture) and sampling latency (ms per motion: z draw, decode, un-normalise,
// integrate to global positions). If Debian's python3-torch is installed, runs
// scripts/bench_model_pytorch.py with the same network and batch and prints the ratio.
//
//   build-model/bench/bench_model [--batches N] [--no-pytorch]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <unistd.h>

#include "core/paths.hpp"
#include "generator/model.hpp"
#include "motion/representation.hpp"

using namespace natlab;
using clock_type = std::chrono::steady_clock;

int main(int argc, char** argv) {
  int batches = 4;
  bool pytorch = true;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--batches") && i + 1 < argc) batches = std::atoi(argv[++i]);
    if (!std::strcmp(argv[i], "--no-pytorch")) pytorch = false;
  }
  const std::string root = NATLAB_SOURCE_DIR;
  Dataset full = load_dataset(root + "/data/bandai-namco.npz");
  // (batches + 1) × 256 clips with augmentation: the first batch is a warm-up and not timed.
  const int batch = 256, want = (batches + 1) * batch / 2;
  Dataset ds = full;
  ds.clips.clear(), ds.labels.clear(), ds.is_test.clear(), ds.origins.clear(),
      ds.provenance.clear();
  auto train_idx = full.indices(false);
  for (int k = 0; k < want; ++k) {
    int i = train_idx[static_cast<std::size_t>(k) % train_idx.size()];
    ds.clips.insert(ds.clips.end(), full.clip(i), full.clip(i) + full.clip_floats());
    ds.labels.push_back(full.labels[static_cast<std::size_t>(i)]);
    ds.is_test.push_back(0);
    ds.origins.insert(ds.origins.end(), &full.origins[static_cast<std::size_t>(i) * 3],
                      &full.origins[static_cast<std::size_t>(i) * 3] + 3);
    ds.provenance.push_back(full.provenance[static_cast<std::size_t>(i)]);
  }
  ModelConfig mc;
  TrainConfig tc;
  tc.epochs = 1;
  tc.batch = batch;
  Model probe(mc);
  std::printf(
      "DGHMM bench: channels %d/%d/%d, final %d, latent %d, T %d, D %d, %lld parameters, %u "
      "threads\n",
      mc.channels[0], mc.channels[1], mc.channels[2], mc.final_channels, mc.latent, mc.window,
      mc.dims, static_cast<long long>(probe.parameter_count()),
      std::thread::hardware_concurrency());

  auto dir =
      std::filesystem::temp_directory_path() / ("natlab-bench-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  tc.mirror = false;  // (batches + 1) batches, as sized above
  double cpp_rate = 0;
  // The default decoder (linear up-sampling + velocity loss) and the thesis's (transposed
  // convolutions, plain L2), which the PyTorch comparison below implements.
  for (const char* upsample : {"linear", "transposed"}) {
    ModelConfig variant = mc;
    variant.upsample = upsample;
    variant.velocity_weight = std::string(upsample) == "linear" ? 1.0 : 0.0;
    clock_type::time_point last;
    double timed = 0;
    int timed_clips = 0;
    TrainCallbacks cb;
    cb.on_batch = [&](int, int b, int, double, double) {
      auto now = clock_type::now();
      if (b >= 2) {
        timed += std::chrono::duration<double>(now - last).count();
        timed_clips += batch;
      }
      last = now;
    };
    last = clock_type::now();
    train(ds, variant, tc, (dir / "bench.pt").string(), {}, cb);
    cpp_rate = timed_clips / timed;
    std::printf(
        "training (libtorch C++, %s decoder): %.1f clips/s  (%.2f s per batch of %d, %d batches "
        "timed)\n",
        upsample, cpp_rate, timed / (timed_clips / batch), batch, timed_clips / batch);
  }

  // Sampling latency with the shipped model when present.
  std::string model_path = paths::default_model();
  Model model = std::filesystem::exists(model_path) ? Model::load(model_path) : Model(mc);
  for (int n : {1, 15}) {
    const int reps = n == 1 ? 20 : 3;
    auto t0 = clock_type::now();
    for (int r = 0; r < reps; ++r) {
      auto z = model.sample_latents(n, static_cast<std::uint64_t>(r));
      auto clips = model.unnormalise(model.decode(z, n));
      for (int i = 0; i < n; ++i)
        decode_motion(clips.data() + static_cast<std::size_t>(i) *
                                         static_cast<std::size_t>(mc.window * mc.dims),
                      mc.window, 60.0, {});
    }
    double ms = 1000.0 * std::chrono::duration<double>(clock_type::now() - t0).count() / (reps * n);
    std::printf("sampling: %.2f ms per motion (batches of %d, %d repetitions)\n", ms, n, reps);
  }
  std::filesystem::remove_all(dir);

  const std::string script = root + "/scripts/bench_model_pytorch.py";
  if (pytorch && std::filesystem::exists("/usr/bin/python3") && std::filesystem::exists(script)) {
    // Same thread count as the C++ run (PyTorch's own default here is 1).
    std::string cmd = "/usr/bin/python3 " + script + " --batches " + std::to_string(batches) +
                      " --threads " + std::to_string(std::thread::hardware_concurrency()) + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    double py_rate = 0;
    char line[512];
    while (p && std::fgets(line, sizeof line, p)) {
      std::fputs(line, stdout);
      std::sscanf(line, "training (PyTorch %*[^)]): %lf", &py_rate);
    }
    if (p) pclose(p);
    if (py_rate > 0) std::printf("ratio libtorch C++ / PyTorch: %.2f\n", cpp_rate / py_rate);
  }
  return 0;
}
