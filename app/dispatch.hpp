#pragma once
// natlab is three executables, the way git runs its subcommands, so that a command loads only
// the libraries it uses (start-up: docs/NOTES.md, "Layout and habits"):
//   natlab        dataset, analyze, stats, demo, and the help of every command (motion/,
//                 analysis/: no libtorch, no SDL, no FFmpeg)
//   natlab-model  the commands in commands_model.cpp and commands_stimuli.cpp: train, sample,
//                 encode, interpolate, evaluate, stimuli, render, figure (generator/: libtorch)
//   natlab-study  run, the study app (experiment/: SDL2, OpenGL, video decoding)
// natlab lists every subcommand in its --help and hands a helper's command over with execv,
// from its own folder, with the same argv: same process, so exit status and signals are the
// command's own, and `natlab train --help` is natlab-model's help.
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

namespace natlab::cli {

// A subcommand of a helper executable, as natlab's help shows it. `group` says where natlab lists
// it ("model": add_model_commands, "stimuli": add_stimuli_commands, "study": add_run_command), so
// the help keeps the order that one executable had.
struct HelperCommand {
  const char* program;  // natlab-model or natlab-study
  const char* group;
  const char* name;
  const char* description;
};

// Written at build time by each helper (`natlab-model --list-commands FILE`, app/CMakeLists.txt),
// so names and descriptions are the helpers' own and cannot drift.
extern const std::vector<HelperCommand> helper_commands;

// The helper command that argv[1] names, or nullptr; nullptr also for a subcommand of a helper's
// command that natlab runs itself (runs_in_natlab).
const HelperCommand* find_helper_command(int argc, char** argv);

// Whether argv names a subcommand of a helper's command that needs none of the helper's
// libraries and runs in natlab itself: `stimuli check` (stimuli build needs the model).
bool runs_in_natlab(int argc, char** argv);

// Replaces this process with `program` (beside this executable), argv unchanged. Returns only
// when that fails, after printing why; the return value is the exit status to use.
int exec_helper(const char* program, char** argv);

// Adds the helpers' subcommands of `group` (name and description) to natlab's command line.
void add_helper_commands(CLI::App& app, std::string_view group, char** argv);

// A helper's main(): registers its commands (each function tagged with its group), then either
// writes its entries of helper_commands (`PROGRAM --list-commands FILE`, a build step) or runs
// the command line as natlab would. A group named "" is left out of helper_commands: another
// helper hands its commands over with exec_helper (natlab-study's `figure latent` and `figure
// trajectory` run in natlab-model, commands_figure.cpp).
using CommandGroup = std::pair<const char*, void (*)(CLI::App&)>;
int helper_main(const char* program, const std::vector<CommandGroup>& groups, int argc,
                char** argv);

// Parses argv with `app` and runs the chosen subcommand; prints errors the natlab way and
// returns the exit status (0, 1 for natlab::Error, 2 for other exceptions, CLI11's for usage).
int run_app(CLI::App& app, int argc, char** argv);

// natlab's description of itself, the first line of every --help.
inline constexpr const char* kDescription =
    "natlab: naturalness studies of human motion — datasets, a generative model, stimuli, a study "
    "app and its "
    "statistics";

}  // namespace natlab::cli
