#pragma once
// The study protocol file (TOML, see docs/protocol.md): the stimulus set and how it is rendered.
// This reader reads the top level and [stimuli]; [render] is the renderer's table
// (stimuli/render_table.hpp), [session] the study app's (experiment/session_protocol.hpp). No
// libtorch, no GL, no FFmpeg: natlab's own commands (power, export web) check a whole protocol
// with it.
//
// Every value has a default; an unknown key, a wrong type or an impossible value is a
// natlab::Error of the form "FILE:LINE: KEY: what is wrong".
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/toml_section.hpp"
#include "motion/foot_lock.hpp"
#include "motion/stimulus_steps.hpp"
#include "stimuli/render_table.hpp"

namespace natlab {

inline constexpr int kProtocolVersion = 1;

struct StimulusProtocol {
  std::string
      dataset;  // "" → the default dataset; relative paths are relative to the protocol file
  std::string model;  // "" → the default model
  int frames = 240;   // frames per stimulus (must equal the dataset's and the model's window)
  int fps = 60;
  std::uint64_t seed = 1;
  int gen = 15;  // [stimuli.gen] count
  // [stimuli.gen] sampling: "prior" (z ~ N(0, I), the thesis), "aggregate" (z from a Gaussian
  // fitted to the training clips' latent means) or "mixture" (the model's fitted mixture prior);
  // see draw_latents in generator/model.hpp.
  std::string gen_sampling = "prior";
  // [stimuli.gen] classes (mixture only): draw from these classes of the training clips; empty:
  // all. match = "orig" (mixture only): Gen gets the class mix of the set's Orig clips.
  std::vector<std::string> gen_classes;
  std::string gen_match = "none";
  int orig = 15;                          // [stimuli.orig] count
  std::vector<std::string> orig_classes;  // [stimuli.orig] classes; empty: any class
  int bln = 15;                           // [stimuli.bln] count
  double bln_weight = 0.5;                // [stimuli.bln] weight of the first clip of each pair
  // foot_lock = true, or a [stimuli.foot_lock] table (enabled + the options): lock_feet on
  // every stimulus of every category, with the same options (motion/foot_lock.hpp).
  bool foot_lock = false;
  FootLockOptions foot_lock_options;
  // [stimuli.conform]: bone lengths of the standard character (enabled, method, categories);
  // [stimuli.floor]: one floor height for every stimulus (enabled, height). Both on by default.
  ConformOptions conform;
  FloorOptions floor;
  // Everything a decoded motion goes through before participants see it.
  StimulusSteps steps() const { return {conform, foot_lock, foot_lock_options, floor}; }
};

struct Protocol {
  std::string path;  // where it was read from ("" for the defaults)
  std::string name = "naturalness";
  StimulusProtocol stimuli;
  RenderProtocol render;
  std::string resolve(const std::string& relative) const;  // a path relative to the protocol file
  // The line of every key the file gives ("stimuli.orig.count" → 12), and the prefix
  // "FILE:LINE: KEY: " for messages about a value that turns out impossible later (e.g. more
  // Orig than test clips); "" for a key the file does not give.
  std::map<std::string, long> lines;
  std::string where(const std::string& key) const;
};

Protocol load_protocol(const std::string& path);
// From a file already parsed (a command that also reads the [session] part parses it once).
Protocol parse_protocol(const TomlFile& file);
// `path` names the text in error messages and anchors relative paths.
Protocol parse_protocol(const std::string& text, const std::string& path);

}  // namespace natlab
