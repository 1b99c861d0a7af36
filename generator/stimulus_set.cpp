#include "generator/stimulus_set.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "core/median.hpp"
#include "core/splitmix64.hpp"
#include "generator/model.hpp"
#include "motion/motion_io.hpp"
#include "motion/representation.hpp"

namespace natlab {

namespace {

using Rng = SplitMix64;  // a seed means the same set everywhere

template <class T>
void shuffle(std::vector<T>& v, Rng& rng) {
  for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[rng.below(i)]);
}

Stimulus make_stimulus(std::string category, std::vector<float> rep, int frames, double fps,
                       nlohmann::json provenance) {
  Stimulus s;
  s.category = std::move(category);
  s.representation = std::move(rep);
  s.motion = decode_motion(s.representation.data(), frames, fps, RootState{});
  s.provenance = std::move(provenance);
  s.cues = measure_cues(s.motion);
  return s;
}

// Which source frames a dataset clip shows: the take, its frame range at 60 fps and whether
// it was padded.
nlohmann::json shown_frames(const Dataset& ds, int clip) {
  const ClipProvenance& pr = ds.provenance[static_cast<std::size_t>(clip)];
  return {{"clip", clip},
          {"source", ds.sources[static_cast<std::size_t>(pr.source)]},
          {"frames_60fps", {pr.start, pr.end}},
          {"padded", pr.padded}};
}

// A test clip may become an Orig stimulus (or part of a Bln one) only when it was not padded and
// shows no frozen frames once decoded as the stimulus would be.
bool is_clean_orig(const Dataset& ds, int clip) {
  if (ds.provenance[static_cast<std::size_t>(clip)].padded) return false;
  const Motion m = decode_motion(ds.clip(clip), ds.window, ds.fps, RootState{});
  return count_frozen_frames(m) == 0;
}

// With the mixture prior, the class of every Gen stimulus: drawn by its share of the training
// clips among [stimuli.gen] classes (all when none are given), or the Orig set's class mix
// (match = "orig"). Empty for the other sampling rules.
std::vector<std::string> gen_class_list(const Protocol& protocol, const Dataset& ds,
                                        const Model& model, const std::vector<int>& orig,
                                        std::uint64_t seed) {
  const StimulusProtocol& p = protocol.stimuli;
  if (p.gen_sampling != "mixture") return {};
  auto at = [&](const char* key) {
    const std::string w = protocol.where(key);
    return w.empty() ? std::string(key) + ": " : w;
  };
  std::vector<std::string> names;
  if (p.gen_match == "orig") {
    if (orig.empty())
      throw Error(at("stimuli.gen.match") +
                  "match = \"orig\" needs Orig stimuli, the protocol asks for none");
    std::vector<std::string> reference;
    for (int i : orig)
      reference.push_back(
          ds.label_names[static_cast<std::size_t>(ds.labels[static_cast<std::size_t>(i)])]);
    names = matching_class_mix(reference, p.gen);
  } else {
    for (const auto& name : p.gen_classes)
      if (std::find(ds.label_names.begin(), ds.label_names.end(), name) == ds.label_names.end()) {
        std::string known;
        for (const auto& n : ds.label_names) known += (known.empty() ? "" : ", ") + n;
        throw Error(at("stimuli.gen.classes") + "the dataset has no class '" + name + "' (it has " +
                    known + ")");
      }
    const LatentPrior* prior = model.latent_prior();
    if (!prior) return {};  // draw_latents names what is missing
    std::vector<int> which;
    try {
      which = prior->draw_classes(p.gen, p.gen_classes, seed);
    } catch (const Error& e) {
      throw Error(at("stimuli.gen.classes") + e.what());
    }
    for (int c : which) names.push_back(prior->classes[static_cast<std::size_t>(c)]);
  }
  return names;
}

}  // namespace

std::map<std::string, double> category_spread(const StimulusSet& set) {
  std::map<std::string, std::vector<const Motion*>> by;
  for (const auto& s : set.stimuli) by[s.category].push_back(&s.motion);
  std::map<std::string, double> spread;
  for (const auto& [category, motions] : by) spread[category] = mean_pairwise_distance_mm(motions);
  return spread;
}

StimulusSet build_stimulus_set(const Protocol& protocol, const StimulusSources& src,
                               std::uint64_t seed) {
  const StimulusProtocol& p = protocol.stimuli;
  if (!src.dataset) throw Error("no dataset given for the stimulus set");
  const Dataset& ds = *src.dataset;
  const int T = ds.window, D = ds.dims;
  if (D != kRepresentationDims)
    throw Error("dataset has " + std::to_string(D) + " channels per frame, expected 66");
  if (p.frames != T)
    throw Error(protocol.path + ": stimuli.frames is " + std::to_string(p.frames) +
                " but the dataset's clips are " + std::to_string(T) + " frames");
  if (std::abs(ds.fps - p.fps) > 1e-9)
    throw Error("dataset is at " + std::to_string(ds.fps) + " fps, the protocol at " +
                std::to_string(p.fps));
  Rng rng(seed);
  const std::uint64_t gen_seed = rng.next() >> 1;  // what the model's sampler gets
  StimulusSet set;
  std::vector<Stimulus>& out = set.stimuli;

  // Orig: distinct test-split clips of the requested classes.
  std::vector<int> pool;
  std::set<int> wanted;
  for (const auto& name : p.orig_classes) {
    auto it = std::find(ds.label_names.begin(), ds.label_names.end(), name);
    if (it == ds.label_names.end()) {
      std::string known;
      for (const auto& n : ds.label_names) known += (known.empty() ? "" : ", ") + n;
      const std::string at = protocol.where("stimuli.orig.classes");
      throw Error((at.empty() ? "stimuli.orig.classes: " : at) + "the dataset has no class '" +
                  name + "' (it has " + known + ")");
    }
    wanted.insert(static_cast<int>(it - ds.label_names.begin()));
  }
  // Only clean clips: never padded, and no frozen frames once decoded (what participants see).
  std::size_t in_classes = 0;
  for (int i : ds.indices(true)) {
    if (!wanted.empty() && !wanted.count(ds.labels[static_cast<std::size_t>(i)])) continue;
    ++in_classes;
    if (is_clean_orig(ds, i)) pool.push_back(i);
  }
  if (p.orig > static_cast<int>(pool.size()))
    throw Error(protocol.where("stimuli.orig.count") + "asked for " + std::to_string(p.orig) +
                " Orig clips but the dataset's test split has only " + std::to_string(pool.size()) +
                " clean clips (not padded, no frozen frames)" +
                (wanted.empty() ? "" : " of the requested classes") + ", of " +
                std::to_string(in_classes) + " test clips");
  for (std::size_t k = 0; k < static_cast<std::size_t>(p.orig); ++k)
    std::swap(pool[k], pool[k + rng.below(pool.size() - k)]);
  std::vector<int> orig(pool.begin(), pool.begin() + p.orig);

  // Ids: random, distinct, assigned in creation order from the seeded generator.
  std::set<std::string> used;
  auto new_id = [&] {
    for (;;) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "%06llx",
                    static_cast<unsigned long long>(rng.next() & 0xFFFFFF));
      if (used.insert(buf).second) return std::string(buf);
    }
  };

  std::vector<std::string> orig_ids;
  for (int i : orig) {
    const ClipProvenance& pr = ds.provenance[static_cast<std::size_t>(i)];
    RootState o = ds.origin(i);
    nlohmann::json prov = {
        {"dataset", src.dataset_path},
        {"dataset_fingerprint", ds.fingerprint()},
        {"clip", i},
        {"class", ds.label_names[static_cast<std::size_t>(ds.labels[static_cast<std::size_t>(i)])]},
        {"source", ds.sources[static_cast<std::size_t>(pr.source)]},
        {"frames_60fps", {pr.start, pr.end}},
        {"padded", pr.padded},
        {"source_origin", {o.x, o.z, o.heading}}};
    const float* c = ds.clip(i);
    out.push_back(make_stimulus("Orig", std::vector<float>(c, c + ds.clip_floats()), T, ds.fps,
                                std::move(prov)));
    out.back().id = new_id();
    orig_ids.push_back(out.back().id);
  }

  // Bln: distinct unordered pairs of Orig clips while there are enough of them.
  if (p.bln > 0) {
    std::size_t n = orig.size();
    if (n < 2)
      throw Error("stimuli.bln needs at least 2 Orig clips to blend, the protocol asks for " +
                  std::to_string(n));
    std::set<std::pair<std::size_t, std::size_t>> pairs;
    std::size_t max_pairs = n * (n - 1) / 2;
    const float w = static_cast<float>(p.bln_weight);
    for (int k = 0; k < p.bln; ++k) {
      std::size_t a, b;
      do {
        a = rng.below(n);
        b = rng.below(n - 1);
        if (b >= a) ++b;
      } while (pairs.size() < max_pairs && pairs.count({std::min(a, b), std::max(a, b)}));
      pairs.insert({std::min(a, b), std::max(a, b)});
      const float* ca = ds.clip(orig[a]);
      const float* cb = ds.clip(orig[b]);
      std::vector<float> rep(ds.clip_floats());
      for (std::size_t i = 0; i < rep.size(); ++i) rep[i] = w * ca[i] + (1.0f - w) * cb[i];
      nlohmann::json prov = {{"a", orig_ids[a]},
                             {"b", orig_ids[b]},
                             {"weight_a", p.bln_weight},
                             {"clips", {orig[a], orig[b]}},
                             {"sources", {shown_frames(ds, orig[a]), shown_frames(ds, orig[b])}}};
      out.push_back(make_stimulus("Bln", std::move(rep), T, ds.fps, std::move(prov)));
      out.back().id = new_id();
    }
  }

  // Gen: z from the sampling rule (the thesis: N(0, I)) through the model's decoder.
  if (p.gen > 0) {
    if (!src.model)
      throw Error("the protocol asks for " + std::to_string(p.gen) +
                  " Gen stimuli but no model was given");
    const Model& model = *src.model;
    model.check_compatible(ds);
    const int latent = model.config().latent;
    const std::vector<std::string> gen_classes =
        gen_class_list(protocol, ds, model, orig, gen_seed);
    std::vector<float> z = gen_classes.empty()
                               ? draw_latents(model, p.gen_sampling, p.gen, gen_seed, &ds)
                               : draw_mixture_latents(model, gen_classes, gen_seed);
    std::vector<float> clips = model.unnormalise(model.decode(z, p.gen));
    const std::size_t per = static_cast<std::size_t>(T) * D;
    if (clips.size() != per * static_cast<std::size_t>(p.gen))
      throw Error("the model decoded clips of an unexpected size");
    for (int k = 0; k < p.gen; ++k) {
      std::vector<float> zk(z.begin() + static_cast<std::ptrdiff_t>(k) * latent,
                            z.begin() + static_cast<std::ptrdiff_t>(k + 1) * latent);
      nlohmann::json prov = {{"model", src.model_path},
                             {"seed", gen_seed},
                             {"sampling", p.gen_sampling},
                             {"index", k},
                             {"latent", zk}};
      if (!gen_classes.empty()) prov["class"] = gen_classes[static_cast<std::size_t>(k)];
      if (model.info().is_object()) prov["model_info"] = model.info();
      std::vector<float> rep(clips.begin() + static_cast<std::ptrdiff_t>(per * k),
                             clips.begin() + static_cast<std::ptrdiff_t>(per * (k + 1)));
      out.push_back(make_stimulus("Gen", std::move(rep), T, ds.fps, std::move(prov)));
      out.back().id = new_id();
    }
  }

  // The same steps after decoding for every category (conform, foot lock, floor); the cues are
  // measured on what participants see, and kept as decoded for comparison.
  const StimulusSteps steps = p.steps();
  for (Stimulus& s : out) {
    PreparedMotion prepared = prepare_stimulus_motion(s.motion, steps, s.category);
    if (prepared.report.empty()) continue;
    s.steps = {{"report", std::move(prepared.report)}, {"cues_decoded", s.cues.to_json()}};
    s.motion = std::move(prepared.motion);
    s.cues = measure_cues(s.motion);
  }

  shuffle(out, rng);
  set.header = {{"format", kStimulusSetFormat},
                {"version", kStimulusSetVersion},
                {"seed", seed},
                {"protocol", protocol.path},
                {"protocol_name", protocol.name},
                {"fps", p.fps},
                {"frames", T},
                {"joints", joint::count},
                {"units", "metres, Y up; each file T x 21 x 3 float32"},
                {"start", "every stimulus is decoded from the origin, facing +Z"},
                {"dataset", src.dataset_path},
                {"dataset_fingerprint", ds.fingerprint()},
                {"model", p.gen > 0 ? src.model_path : ""},
                {"counts", {{"Gen", p.gen}, {"Orig", p.orig}, {"Bln", p.bln}}}};
  nlohmann::json spread =
      nlohmann::json::object();  // null where a category has fewer than 2 stimuli
  for (const auto& [category, mm] : category_spread(set))
    spread[category] = std::isfinite(mm) ? nlohmann::json(mm) : nlohmann::json(nullptr);
  set.header["spread_mm"] = spread;
  set.header["steps"] = steps.to_json();
  return set;
}

nlohmann::json StimulusSet::manifest() const {
  nlohmann::json m = header;
  m["stimuli"] = nlohmann::json::array();
  for (const auto& s : stimuli)
    m["stimuli"].push_back({{"id", s.id},
                            {"category", s.category},
                            {"file", s.id + ".npy"},
                            {"video", s.id + ".mp4"},
                            {"frames", s.motion.frames},
                            {"provenance", s.provenance},
                            {"cues", s.cues.to_json()}});
  for (std::size_t i = 0; i < stimuli.size(); ++i)  // what each step did, where one ran
    if (!stimuli[i].steps.is_null()) m["stimuli"][i]["steps"] = stimuli[i].steps;
  return m;
}

const Stimulus* StimulusSet::find(const std::string& id) const {
  for (const auto& s : stimuli)
    if (s.id == id) return &s;
  return nullptr;
}

void write_stimulus_set(const StimulusSet& set, const std::string& dir, bool force,
                        const std::vector<output::Input>& inputs) {
  namespace fs = std::filesystem;
  const output::OutputFolder folder = output::prepare_output_folder(
      dir, force, "stimuli build", output::StimulusSetFolder::replace_with_force, inputs);
  const std::string path = (fs::path(dir) / "manifest.json").string();
  // The earlier set's files, as its manifest names them (only plain names inside dir are used).
  std::vector<std::string> old_files, old_videos;
  if (folder.format == kStimulusSetFormat) {
    try {
      std::ifstream in(path);
      nlohmann::json old = nlohmann::json::parse(in);
      for (const auto& s : old.at("stimuli")) {
        if (s.contains("file")) old_files.push_back(s.at("file").get<std::string>());
        if (s.contains("video")) old_videos.push_back(s.at("video").get<std::string>());
      }
    } catch (const std::exception& e) {
      throw Error("cannot read the earlier manifest " + path + ": " + e.what());
    }
  }
  std::set<std::string> written;
  for (const auto& s : set.stimuli) written.insert(s.id + ".npy");
  for (const auto& name : written)
    output::check_output_file((fs::path(dir) / name).string(), inputs, "stimulus file");
  output::check_output_file(path, inputs, "the manifest");
  // Videos of the earlier set no longer match (render makes the new ones); its motion files go
  // once the new manifest names the new ones.
  // A tampered manifest cannot make this delete anything else: only .npy and .mp4 files, never an
  // input, never a file of the new set, only inside dir (remove_inside).
  auto remove_old = [&](const std::string& name, const char* ext) {
    const std::string normal = fs::path(name).lexically_normal().string();
    if (!normal.ends_with(ext) || written.count(normal)) return;
    for (const auto& in : inputs)
      if (output::same_file((fs::path(dir) / normal).string(), in.path)) return;
    output::remove_inside(dir, normal);
  };
  for (const auto& name : old_videos) remove_old(name, ".mp4");
  for (const auto& s : set.stimuli)
    output::write_atomically((fs::path(dir) / (s.id + ".npy")).string(),
                             [&](const std::string& tmp) { save_motion_npy(tmp, s.motion); });
  output::write_text_atomically(path, set.manifest().dump(2) + "\n");
  for (const auto& name : old_files) remove_old(name, ".npy");
}

std::string describe_cues(const StimulusSet& set) {
  std::map<std::string, std::vector<const Stimulus*>> by;
  for (const auto& s : set.stimuli) by[s.category].push_back(&s);
  const std::map<std::string, double> spread = category_spread(set);
  std::ostringstream os;
  char line[200];
  std::snprintf(line, sizeof line, "%-6s %4s %16s %12s %16s %14s %13s %10s\n", "median", "n",
                "planted foot m/s", ">8 Hz share", "root jitter m/s2", "bone length CV",
                "frozen frames", "spread mm");
  os << line;
  for (const char* cat : {"Orig", "Bln", "Gen"}) {
    auto it = by.find(cat);
    if (it == by.end()) continue;
    std::vector<double> planted, high, jitter, cv;
    long frozen = 0;
    for (const auto* s : it->second) {
      planted.push_back(s->cues.planted_foot_speed);
      high.push_back(s->cues.high_frequency_share);
      jitter.push_back(s->cues.root_jitter);
      cv.push_back(s->cues.bone_length_cv);
      frozen += s->cues.frozen_frames;
    }
    const double mm = spread.at(cat);
    const std::string spread_text = std::isfinite(mm) ? std::to_string(std::lround(mm)) : "-";
    std::snprintf(line, sizeof line, "%-6s %4zu %16.3f %12.3f %16.2f %14.4f %13ld %10s\n", cat,
                  it->second.size(), median(planted), median(high), median(jitter), median(cv),
                  frozen, spread_text.c_str());
    os << line;
  }
  os << "(frozen frames: the sum over the category; spread: mean distance between its stimuli, "
        "body-local)\n";
  return os.str();
}

}  // namespace natlab
