// natlab figure: a paper figure of a motion (stimuli/figure.hpp), the training curves of a
// model's log, and the model's latent and trajectory figures, which run a model and so are
// handed over to natlab-model (commands_model_figures.cpp). Runs in natlab-study.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "analysis/model_figures.hpp"
#include "app/commands.hpp"
#include "app/figure_commands.hpp"
#include "app/dispatch.hpp"
#include "core/error.hpp"
#include "core/output_file.hpp"
#include "motion/motion_io.hpp"
#include "stimuli/figure.hpp"

namespace natlab::cli {
namespace {

namespace fs = std::filesystem;

std::vector<double> parse_times(const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      out.push_back(std::stod(item, &used));
      if (used != item.size() || !std::isfinite(out.back())) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw Error("--times: '" + item + "' is not a number of seconds");
    }
  }
  return out;
}

void check_figure_path(const std::string& out) {
  if (!out.ends_with(".png") && !out.ends_with(".svg"))
    throw Error("figure file must end in .png or .svg: " + out);
}

// `natlab figure NAME ARGS…` for a figure of natlab-model: the same command line, run there.
[[noreturn]] void hand_over(const char* name, const std::vector<std::string>& rest) {
  std::vector<std::string> args{"natlab", "figure", name};
  args.insert(args.end(), rest.begin(), rest.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::exit(exec_helper("natlab-model", argv.data()));
}

void add_training_figure(CLI::App* figure) {
  struct Args {
    std::string log, out, title;
    double png_scale = 3;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = figure->add_subcommand(
      "training",
      "Training curves of a model's log (MODEL.log.csv): loss and reconstruction, KL, alpha and "
      "test error (mm) per epoch; no model needed");
  cmd->add_option("log", a->log, "training log CSV (natlab train writes MODEL.log.csv)")
      ->required();
  cmd->add_option("--out,-o", a->out, "output FILE.png or FILE.svg (not the log)")->required();
  cmd->add_option("--title", a->title, "title above the panels (default: the log's file name)");
  add_png_scale_option(cmd, a->png_scale);
  cmd->callback([a] {
    check_figure_path(a->out);
    output::check_output_file(a->out, {{"log", a->log}});
    const auto log = analysis::read_training_log(a->log);
    const auto spec = analysis::training_figure(
        log, a->title.empty() ? fs::path(a->log).filename().string() + ": " +
                                    std::to_string(log.size()) + " epochs"
                              : a->title);
    output::write_atomically(
        a->out, [&](const std::string& tmp) { analysis::write_panels(spec, tmp, a->png_scale); },
        /*keep_extension=*/true);
    std::cout << "wrote " << a->out << "\n";
  });
}

}  // namespace

void add_figure_commands(CLI::App& app) {
  struct FigureArgs {
    std::string motion, style = "stroboscopic", out, times;
    FigureOptions options;
  };
  auto f = std::make_shared<FigureArgs>();
  auto* figure = app.add_subcommand(
      "figure",
      "Paper figure of a motion (SPEC §4), orthographic side view: stroboscopic (poses side "
      "by side along the path) or rotoscopic (all poses overlaid, lighter early, darker late); "
      "and the model's figures: figure latent, figure trajectory, figure training");
  // Not ->required(): CLI11 would take `latent` for the motion while a required positional is
  // unfilled. The callback asks for both when no figure subcommand is given.
  figure->add_option("motion", f->motion, "motion .npy (T x 21 x 3, metres, 60 fps)");
  figure->add_option("--style", f->style, "stroboscopic or rotoscopic")
      ->check(CLI::IsMember({"stroboscopic", "rotoscopic"}));
  figure->add_option("--out,-o", f->out, "output FILE.png or FILE.svg (not the motion)");
  figure->add_option(
      "--times", f->times,
      "stroboscopic: comma-separated times in seconds (default: --poses evenly spaced)");
  figure->add_option("--poses", f->options.poses, "stroboscopic: number of evenly spaced poses")
      ->check(CLI::Range(1, 200));
  figure->add_option("--stride", f->options.stride, "rotoscopic: frames between overlaid poses")
      ->check(CLI::PositiveNumber);
  figure->add_option("--scale", f->options.pixels_per_metre, "pixels per metre");
  for (const auto& c : model_figure_commands) {
    auto* sub = figure->add_subcommand(c.name, std::string(c.description) + " (runs a model)");
    sub->prefix_command();  // natlab-model parses the rest, --help included
    sub->set_help_flag();
    sub->callback([sub, name = c.name] { hand_over(name, sub->remaining()); });
  }
  add_training_figure(figure);
  figure->callback([f, figure] {
    if (!figure->get_subcommands().empty()) return;  // figure training ran
    if (f->motion.empty() || f->out.empty())
      throw Error(
          "figure: give a motion and --out (natlab figure MOTION --out FILE), or one of "
          "latent, trajectory, training");
    FigureOptions o = f->options;
    o.style = f->style == "rotoscopic" ? FigureStyle::rotoscopic : FigureStyle::stroboscopic;
    if (!f->times.empty()) o.times = parse_times(f->times);
    check_figure_path(f->out);
    output::check_output_file(f->out, {{"motion", f->motion}});
    Motion motion = load_motion_npy(f->motion);
    output::write_atomically(
        f->out, [&](const std::string& tmp) { write_figure(motion, tmp, o); },
        /*keep_extension=*/true);
    std::cout << "wrote " << f->out << "\n";
  });
}

}  // namespace natlab::cli
