#include "motion/dataset_builder.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <regex>
#include <thread>

#include "core/build_info.hpp"
#include "core/error.hpp"
#include "motion/clip_codes.hpp"

namespace fs = std::filesystem;

namespace natlab {
namespace {

struct Take {
  std::string path, relative, label;
  Motion motion;
  std::vector<Window> windows;
  std::vector<EncodedMotion> encoded;
};

std::string read_text(const fs::path& p) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec))
    throw Error("cannot open " + p.string() + (fs::exists(p, ec) ? ": not a regular file" : ""));
  std::ifstream in(p);
  if (!in) throw Error("cannot open " + p.string());
  try {
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  } catch (const std::ios_base::failure& e) {
    throw Error("cannot read " + p.string() + ": " + e.code().message());
  }
}

// content_label.txt line i, without the "dataset-N_" prefix.
std::string bandai_json_label(const fs::path& bvh) {
  fs::path json_path = fs::path(bvh).replace_extension(".json");
  fs::path labels_path = bvh.parent_path() / "content_label.txt";
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_text(json_path));
  } catch (const nlohmann::json::exception& e) {
    throw Error(json_path.string() + ": " + e.what());
  }
  if (!j.contains("content") || !j["content"].is_number_integer())
    throw Error(json_path.string() + ": no integer \"content\" field");
  int index = j["content"].get<int>();
  std::ifstream in(labels_path);
  if (!in)
    throw Error(json_path.string() + ": cannot open " + labels_path.string() + " to name content " +
                std::to_string(index));
  std::string line;
  for (int i = 0; std::getline(in, line); ++i) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (i == index) {
      static const std::regex prefix("^dataset-[0-9]+_");
      return std::regex_replace(line, prefix, "");
    }
  }
  throw Error(json_path.string() + ": content " + std::to_string(index) + " is not in " +
              labels_path.string());
}

std::string regex_label(const fs::path& bvh, const std::string& pattern) {
  std::regex re;
  try {
    re = std::regex(pattern);
  } catch (const std::regex_error& e) {
    throw Error("label pattern '" + pattern + "': " + e.what());
  }
  std::smatch m;
  std::string name = bvh.stem().string();
  if (!std::regex_search(name, m, re) || m.size() < 2)
    throw Error(bvh.string() + ": file name does not match the label pattern '" + pattern + "'");
  return m[1].str();
}

const char* kBandaiPattern = "^dataset-[0-9]+_([^_]+)_";

// Fisher–Yates with an explicitly unbiased draw, so the split is the same on every platform.
void seeded_shuffle(std::vector<int>& v, std::mt19937_64& rng) {
  for (std::size_t i = v.size(); i > 1; --i) {
    std::uint64_t bound = i, limit = UINT64_MAX - UINT64_MAX % bound, r;
    do r = rng();
    while (r >= limit);
    std::swap(v[i - 1], v[r % bound]);
  }
}

// Rounds each value to a multiple of a power of two: the low mantissa bits become zero and
// deflate shrinks the file, while every value is still an exact float32.
// Format version 2 stores such clips as integer codes (motion/clip_codes.hpp).
void quantize_clips(Dataset& ds) {
  for (std::size_t i = 0; i < ds.clips.size(); ++i) {
    const double step = quantize_step(static_cast<int>(i % static_cast<std::size_t>(ds.dims)));
    ds.clips[i] = static_cast<float>(std::round(ds.clips[i] / step) * step);
  }
}

}  // namespace

std::vector<std::string> collect_bvh_files(const std::vector<std::string>& inputs) {
  std::vector<std::string> out;
  for (const auto& in : inputs) {
    std::error_code ec;
    const fs::file_status st = fs::status(in, ec);
    if (fs::is_directory(st)) {
      std::vector<std::string> found;
      try {
        for (const auto& e : fs::recursive_directory_iterator(in))
          if (e.is_regular_file() && e.path().extension() == ".bvh")
            found.push_back(e.path().string());
      } catch (const fs::filesystem_error& e) {
        throw Error(in + ": cannot read this folder: " + e.code().message());
      }
      if (found.empty()) throw Error(in + ": no .bvh files in this folder");
      std::sort(found.begin(), found.end());
      out.insert(out.end(), found.begin(), found.end());
    } else if (fs::is_regular_file(st)) {
      out.push_back(in);
    } else if (fs::exists(st)) {
      const char* kind = fs::is_fifo(st)             ? "a fifo"
                         : fs::is_socket(st)         ? "a socket"
                         : fs::is_character_file(st) ? "a character device"
                         : fs::is_block_file(st)     ? "a block device"
                                                     : "not a regular file";
      throw Error(in + ": is " + std::string(kind) + ", not a BVH file or a folder of them");
    } else {
      throw Error(in + ": no such file or folder");
    }
  }
  return out;
}

std::string take_label(const std::string& bvh_path, const LabelRule& rule) {
  fs::path p(bvh_path);
  if (rule.kind == "bandai-json") return bandai_json_label(p);
  if (rule.kind == "filename") return regex_label(p, kBandaiPattern);
  if (rule.kind == "regex") return regex_label(p, rule.pattern);
  if (rule.kind == "folder") return p.parent_path().filename().string();
  if (rule.kind == "auto") {
    if (fs::exists(fs::path(p).replace_extension(".json")) &&
        fs::exists(p.parent_path() / "content_label.txt"))
      return bandai_json_label(p);
    std::smatch m;
    std::string stem = p.stem().string();
    if (std::regex_search(stem, m, std::regex(kBandaiPattern))) return m[1].str();
    return p.parent_path().filename().string();
  }
  throw Error("unknown label rule '" + rule.kind +
              "' (expected auto, bandai-json, filename, regex, folder)");
}

std::vector<std::uint8_t> stratified_split(const std::vector<std::int32_t>& labels, double fraction,
                                           std::uint64_t seed) {
  if (!(fraction >= 0 && fraction < 1))
    throw Error("test fraction must be in [0, 1), got " + std::to_string(fraction));
  std::map<int, std::vector<int>> by_class;
  for (int i = 0; i < static_cast<int>(labels.size()); ++i)
    by_class[labels[static_cast<std::size_t>(i)]].push_back(i);
  std::vector<std::uint8_t> is_test(labels.size(), 0);
  std::mt19937_64 rng(seed);
  for (auto& [label, members] : by_class) {
    seeded_shuffle(members, rng);
    auto n_test =
        static_cast<std::size_t>(std::floor(fraction * static_cast<double>(members.size()) + 0.5));
    for (std::size_t k = 0; k < n_test; ++k) is_test[static_cast<std::size_t>(members[k])] = 1;
  }
  return is_test;
}

Dataset build_dataset(const std::vector<std::string>& inputs, const DatasetBuildOptions& options) {
  // Settings first, before minutes of import.
  if (options.window.length < 8 || options.window.length > 100'000)
    throw Error("window must be 8 to 100000 frames, got " + std::to_string(options.window.length));
  if (options.window.hop < 1 || options.window.hop > 100'000)
    throw Error("hop must be 1 to 100000 frames, got " + std::to_string(options.window.hop));
  if (!(options.test_fraction >= 0 && options.test_fraction < 1))
    throw Error("test fraction must be in [0, 1), got " + std::to_string(options.test_fraction));
  std::vector<std::string> files = collect_bvh_files(inputs);
  std::vector<Take> takes(files.size());
  for (std::size_t i = 0; i < files.size(); ++i) {
    takes[i].path = files[i];
    // Relative to the input folder it was found under, so datasets carry no machine paths.
    takes[i].relative = fs::path(files[i]).filename().string();
    for (const auto& in : inputs)
      if (fs::is_directory(in) && files[i].rfind(in, 0) == 0)
        takes[i].relative = fs::relative(files[i], in).string();
  }

  // Import and encode takes in parallel; the first error stops the build with its message.
  std::atomic<std::size_t> next{0};
  std::atomic<int> done{0};
  std::mutex error_mutex;
  std::string first_error;
  auto worker = [&] {
    for (std::size_t i; (i = next++) < takes.size();) {
      try {
        Take& t = takes[i];
        t.label = take_label(t.path, options.label);
        t.motion = import_bvh(t.path, options.import);
        t.windows = make_windows(t.motion.frames, options.window);
        for (const auto& w : t.windows)
          t.encoded.push_back(encode_motion(gather_frames(t.motion, w.frame_indices)));
        t.motion = Motion();  // keep only the encoded windows
      } catch (const std::exception& e) {
        std::lock_guard lock(error_mutex);
        // natlab::Errors carry their context; anything else (std::bad_alloc, …) gets the take's.
        if (first_error.empty())
          first_error = dynamic_cast<const Error*>(&e) ? std::string(e.what())
                                                       : takes[i].path + ": " + e.what();
        next = takes.size();
      }
      int d = ++done;
      if (options.progress) {
        std::lock_guard lock(error_mutex);
        options.progress(d, static_cast<int>(takes.size()));
      }
    }
  };
  unsigned n_threads =
      options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::thread> pool;
  for (unsigned k = 0; k < std::min<std::size_t>(n_threads, takes.size()); ++k)
    pool.emplace_back(worker);
  for (auto& th : pool) th.join();
  if (!first_error.empty()) throw Error(first_error);

  Dataset ds;
  ds.window = options.window.length;
  ds.fps = options.import.fps;
  std::map<std::string, int> label_index;
  for (const auto& t : takes) label_index.emplace(t.label, 0);
  for (auto& [name, index] : label_index) {
    index = static_cast<int>(ds.label_names.size());
    ds.label_names.push_back(name);
  }
  nlohmann::json per_take = nlohmann::json::array();
  for (std::size_t s = 0; s < takes.size(); ++s) {
    const Take& t = takes[s];
    ds.sources.push_back(t.relative);
    for (std::size_t w = 0; w < t.windows.size(); ++w) {
      const auto& enc = t.encoded[w];
      ds.clips.insert(ds.clips.end(), enc.frames.begin(), enc.frames.end());
      ds.labels.push_back(label_index.at(t.label));
      ds.origins.insert(ds.origins.end(),
                        {static_cast<float>(enc.start.x), static_cast<float>(enc.start.z),
                         static_cast<float>(enc.start.heading)});
      ds.provenance.push_back(
          {static_cast<int>(s), t.windows[w].start, t.windows[w].end, t.windows[w].padded});
    }
  }
  if (ds.size() == 0) throw Error("no clips: every take was empty");
  if (options.quantize) quantize_clips(ds);
  if (options.split_by == "clip") {
    ds.is_test = stratified_split(ds.labels, options.test_fraction, options.seed);
  } else if (options.split_by == "take") {
    std::vector<std::int32_t> take_labels;
    for (const auto& t : takes) take_labels.push_back(label_index.at(t.label));
    auto take_is_test = stratified_split(take_labels, options.test_fraction, options.seed);
    for (const auto& p : ds.provenance)
      ds.is_test.push_back(take_is_test[static_cast<std::size_t>(p.source)]);
  } else {
    throw Error("unknown split rule '" + options.split_by + "' (expected take or clip)");
  }
  compute_normalisation(ds);
  ds.build = {{"natlab_version", build_info::version},
              {"inputs", inputs.size()},
              {"takes", takes.size()},
              {"joint_map",
               options.import.joint_map ? options.import.joint_map->name : std::string("auto")},
              {"label_rule", options.label.kind},
              {"window", options.window.length},
              {"hop", options.window.hop},
              {"test_fraction", options.test_fraction},
              {"split_by", options.split_by},
              {"reference_skeleton",
               options.import.reference ? options.import.reference->to_json() : nlohmann::json()},
              {"split_seed", options.seed},
              {"resampling", interpolation_name(options.import.resampling)},
              {"quantized", options.quantize}};
  return ds;
}

}  // namespace natlab
