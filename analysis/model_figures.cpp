#include "analysis/model_figures.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "analysis/format.hpp"
#include "core/error.hpp"

namespace natlab::analysis {
namespace {

constexpr std::size_t black = 7;          // palette index
constexpr std::size_t class_colours = 7;  // the palette without black, kept for Gen

// One series of markers per class present in the test set, then Gen; `xy` holds n + m points.
std::vector<PanelSeries> latent_series(const LatentPoints& p, const std::vector<double>& xy) {
  const std::size_t n = p.labels.size(), m = p.gen.size() / static_cast<std::size_t>(p.latent);
  std::vector<PanelSeries> out;
  for (std::size_t c = 0; c < p.label_names.size(); ++c) {
    PanelSeries s;
    s.label = p.label_names[c];
    s.colour = c % class_colours;
    s.shape = c / class_colours;
    s.line = false;
    s.mark = PanelMark::filled;
    s.marker_size = 2.6;
    for (std::size_t i = 0; i < n; ++i)
      if (static_cast<std::size_t>(p.labels[i]) == c)
        s.x.push_back(xy[2 * i]), s.y.push_back(xy[2 * i + 1]);
    if (!s.x.empty()) out.push_back(std::move(s));
  }
  if (m > 0) {
    PanelSeries g;
    g.label = p.gen_label;
    g.colour = black;
    g.line = false;
    g.mark = PanelMark::cross;
    g.marker_size = 2.2;
    g.layer = -1;  // behind the test clips: a dense cloud of Gen would hide them
    for (std::size_t i = n; i < n + m; ++i) g.x.push_back(xy[2 * i]), g.y.push_back(xy[2 * i + 1]);
    out.push_back(std::move(g));
  }
  return out;
}

Panel pca_panel(const LatentPoints& p) {
  const int n = static_cast<int>(p.labels.size()), m = static_cast<int>(p.gen.size()) / p.latent;
  const Pca pca = fit_pca(p.test, n, p.latent, 2);
  std::vector<double> xy = pca_project(pca, p.test, n);
  if (m > 0) {
    const std::vector<double> g = pca_project(pca, p.gen, m);
    xy.insert(xy.end(), g.begin(), g.end());
  }
  Panel panel;
  panel.title = "PCA of the test clips' latent means";
  auto share = [&](int c) {
    return format_fixed(100.0 * pca.variance[static_cast<std::size_t>(c)] / pca.total_variance, 1) +
           " %";
  };
  panel.x_label = "PC 1 (" + share(0) + " of the variance)";
  panel.y_label = "PC 2 (" + share(1) + ")";
  panel.series = latent_series(p, xy);
  return panel;
}

Panel tsne_panel(const LatentPoints& p, TsneOptions o) {
  const int n = static_cast<int>(p.labels.size()), m = static_cast<int>(p.gen.size()) / p.latent;
  std::vector<double> all = p.test;
  all.insert(all.end(), p.gen.begin(), p.gen.end());
  // A small set cannot have 30 effective neighbours: a third of the points, as few as needed.
  o.perplexity = std::min(o.perplexity, (n + m - 1) / 3.0);
  Panel panel;
  panel.title = "t-SNE (perplexity " + format_number(o.perplexity, 3) + ")";
  panel.x_label = "t-SNE 1";
  panel.y_label = "t-SNE 2";
  panel.series = latent_series(p, tsne(all, n + m, p.latent, o));
  return panel;
}

}  // namespace

PanelFigureSpec latent_figure(const LatentPoints& p, const std::string& method,
                              const TsneOptions& tsne_options, const std::string& title) {
  if (method != "pca" && method != "tsne" && method != "both")
    throw Error("latent figure method must be pca, tsne or both, not '" + method + "'");
  if (p.latent < 2) throw Error("latent figure needs at least 2 latent dimensions");
  const std::size_t n = p.labels.size();
  if (n < 4 || p.test.size() != n * static_cast<std::size_t>(p.latent) ||
      p.gen.size() % static_cast<std::size_t>(p.latent) != 0)
    throw Error("latent figure needs at least 4 test clips, " + std::to_string(p.latent) +
                " values each (got " + std::to_string(n) + ")");
  for (int l : p.labels)
    if (l < 0 || static_cast<std::size_t>(l) >= p.label_names.size())
      throw Error("latent figure: label " + std::to_string(l) + " has no class name");
  PanelFigureSpec f;
  f.title = title;
  f.panel_width_pt = 330;
  f.panel_height_pt = 300;
  if (method != "tsne") f.panels.push_back(pca_panel(p));
  if (method != "pca") f.panels.push_back(tsne_panel(p, tsne_options));
  f.columns = static_cast<int>(f.panels.size());
  return f;
}

PanelFigureSpec trajectory_figure(const std::vector<JointTrack>& tracks, double fps,
                                  const std::string& frame_name, const std::string& title) {
  if (tracks.empty()) throw Error("trajectory figure needs at least one joint");
  if (!(fps > 0)) throw Error("trajectory figure needs a positive frame rate");
  PanelFigureSpec f;
  f.title = title;
  f.columns = 3;
  f.panel_width_pt = 220;
  f.panel_height_pt = 160;
  const char* axes[] = {"x", "y", "z"};
  for (const JointTrack& t : tracks) {
    if (t.original.size() % 3 != 0 || t.original.size() != t.reconstruction.size())
      throw Error("trajectory figure: " + t.joint +
                  ": original and reconstruction differ in length");
    const std::size_t frames = t.original.size() / 3;
    for (int a = 0; a < 3; ++a) {
      Panel p;
      p.title = t.joint + " " + axes[a];
      p.x_label = "time (s)";
      p.y_label = std::string(axes[a]) + " (m, " + frame_name + ")";
      PanelSeries orig, recon;
      orig.label = "original";
      orig.colour = black;
      recon.label = "reconstruction";
      recon.colour = 2;  // vermillion
      recon.dashed = true;
      for (std::size_t i = 0; i < frames; ++i) {
        const double time = static_cast<double>(i) / fps;
        orig.x.push_back(time), orig.y.push_back(t.original[3 * i + a]);
        recon.x.push_back(time), recon.y.push_back(t.reconstruction[3 * i + a]);
      }
      p.series = {std::move(orig), std::move(recon)};
      f.panels.push_back(std::move(p));
    }
  }
  return f;
}

namespace {

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

double parse_field(const std::string& text, const std::string& column, const std::string& path,
                   long line) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {}
  throw error_at(path, line, column + ": '" + text + "' is not a number");
}

}  // namespace

std::vector<TrainingEpoch> read_training_log(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot open training log " + path);
  std::string text;
  long line_no = 1;
  if (!std::getline(in, text)) throw error_at(path, 1, "empty file, expected a header line");
  if (!text.empty() && text.back() == '\r') text.pop_back();
  const std::vector<std::string> header = split_csv(text);
  std::map<std::string, std::size_t> column;
  for (std::size_t i = 0; i < header.size(); ++i) column[header[i]] = i;
  for (const char* need : {"epoch", "alpha", "train_loss", "train_recon", "train_kl",
                           "test_recon_mm", "test_kl", "best"})
    if (!column.count(need))
      throw error_at(path, 1,
                     std::string("no column '") + need +
                         "' in the header (a training log "
                         "has epoch,alpha,train_loss,train_recon,train_kl,test_recon_mse,"
                         "test_recon_mm,test_kl,seconds,best)");
  std::vector<TrainingEpoch> out;
  while (std::getline(in, text)) {
    ++line_no;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    if (text.empty()) continue;
    const std::vector<std::string> fields = split_csv(text);
    if (fields.size() != header.size())
      throw error_at(path, line_no,
                     std::to_string(fields.size()) + " fields, the header has " +
                         std::to_string(header.size()));
    auto get = [&](const char* name, double fallback = NAN) {
      auto it = column.find(name);
      return it == column.end() ? fallback : parse_field(fields[it->second], name, path, line_no);
    };
    TrainingEpoch e;
    const double epoch = get("epoch");
    if (!(epoch >= 1) || epoch != std::floor(epoch) || epoch > 1e9)
      throw error_at(path, line_no,
                     "epoch: '" + fields[column["epoch"]] + "' is not an epoch number (1, 2, …)");
    e.epoch = static_cast<int>(epoch);
    e.alpha = get("alpha"), e.train_loss = get("train_loss"), e.train_recon = get("train_recon");
    e.train_kl = get("train_kl"), e.test_recon_mse = get("test_recon_mse");
    e.test_recon_mm = get("test_recon_mm"), e.test_kl = get("test_kl"), e.seconds = get("seconds");
    const double best = get("best");
    if (best != 0 && best != 1) throw error_at(path, line_no, "best: must be 0 or 1");
    e.best = best == 1;
    out.push_back(e);
  }
  if (out.empty()) throw error_at(path, line_no, "no epochs after the header");
  return out;
}

namespace {

bool spans_decades(const std::vector<PanelSeries>& series) {
  double lo = INFINITY, hi = 0;
  for (const auto& s : series)
    for (double v : s.y)
      if (std::isfinite(v) && v > 0) lo = std::min(lo, v), hi = std::max(hi, v);
  return hi > 10 * lo;
}

}  // namespace

PanelFigureSpec training_figure(const std::vector<TrainingEpoch>& log, const std::string& title) {
  if (log.empty()) throw Error("training figure needs at least one epoch");
  PanelFigureSpec f;
  f.title = title;
  f.columns = 2;
  f.panel_width_pt = 270;
  f.panel_height_pt = 200;
  std::optional<double> best;
  for (const auto& e : log)
    if (e.best) best = e.epoch;
  auto series = [&](const char* label, std::size_t colour, double TrainingEpoch::*field,
                    bool dashed = false) {
    PanelSeries s;
    s.label = label;
    s.colour = colour;
    s.dashed = dashed;
    for (const auto& e : log) s.x.push_back(e.epoch), s.y.push_back(e.*field);
    if (log.size() < 30) s.mark = PanelMark::filled, s.shape = 0, s.marker_size = 1.8;
    return s;
  };
  // A log axis where the values span more than a decade (the first epochs' KL can be 10⁵ times
  // the last's); within one, a linear axis shows the differences that matter.
  auto panel = [&](const char* t, const char* y_label, bool log_y, std::vector<PanelSeries> s) {
    Panel p;
    p.title = t, p.x_label = "epoch", p.y_label = y_label, p.log_y = log_y && spans_decades(s);
    p.series = std::move(s);
    p.guide_x = best;
    return p;
  };
  f.panels.push_back(panel("Training loss", "per clip (normalised units)", true,
                           {series("train loss (total)", 0, &TrainingEpoch::train_loss),
                            series("train reconstruction", 5, &TrainingEpoch::train_recon, true)}));
  f.panels.push_back(panel("KL divergence", "nats per clip", true,
                           {series("train KL", 1, &TrainingEpoch::train_kl),
                            series("test KL", 2, &TrainingEpoch::test_kl, true)}));
  f.panels.push_back(
      panel("KL weight", "\u03B1", false, {series("\u03B1", black, &TrainingEpoch::alpha)}));
  f.panels.push_back(panel("Test reconstruction error", "mean joint error (mm)", false,
                           {series("test error (mm)", 3, &TrainingEpoch::test_recon_mm)}));
  f.panels.back().guide_label =
      best ? "model (epoch " + std::to_string(static_cast<int>(*best)) + ")" : "";
  return f;
}

}  // namespace natlab::analysis
