// Every file of an analysis into its folder: results.json, the CSV tables, report.md and
// report.html, the figures; each written under a temporary name and renamed.
#include <cmath>
#include <cstdio>

#include "analysis/figure.hpp"
#include "analysis/format.hpp"
#include "analysis/report.hpp"
#include "core/error.hpp"
#include "core/output_file.hpp"

namespace natlab::analysis {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Under a temporary name, renamed when whole: a failed run leaves the previous file or none.
void write_text(const fs::path& path, const std::string& text, std::vector<std::string>& written) {
  output::write_text_atomically(path.string(), text);
  written.push_back(path.string());
}

// CSV cells: full precision for numbers, quotes where needed.
std::string cell(double x) {
  if (std::isnan(x)) return "NA";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}
std::string pcell(double p) { return std::isnan(p) ? "NA" : (p < 1e-16 ? "<1e-16" : cell(p)); }
std::string quote(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}
std::string csv(const std::vector<std::vector<std::string>>& rows) {
  std::string out;
  for (const auto& row : rows) {
    for (std::size_t i = 0; i < row.size(); ++i) out += (i ? "," : "") + quote(row[i]);
    out += "\n";
  }
  return out;
}

}  // namespace

std::vector<std::string> report_file_names() {
  return {
      "results.json",      "descriptives.csv", "anova.csv",   "tukey.csv",  "repeated_measures.csv",
      "nonparametric.csv", "report.md",        "report.html", "figure.svg", "figure.png",
      "cues.csv",          "cues.svg",         "cues.png",    "items.svg",  "items.png"};
}

std::vector<std::string> write_report(const StudyResults& r, const fs::path& dir) {
  for (const auto& f : r.files)
    for (const auto& name : report_file_names())
      if (output::same_file(f, (dir / name).string()))
        throw Error("--out " + dir.string() + " would overwrite the input " + f + " (as " + name +
                    "): choose another output folder");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error("cannot create '" + dir.string() + "': " + ec.message());
  std::vector<std::string> written;
  write_text(dir / "results.json", to_json(r).dump(2) + "\n", written);

  std::vector<std::vector<std::string>> d{
      {r.config.by, "n", "mean", "sd", "se", "median", "min", "max", "n_ratings", "rating_mean"}};
  for (const auto& x : r.descriptives)
    d.push_back({x.unit.level, std::to_string(x.unit.n), cell(x.unit.mean), cell(x.unit.sd),
                 cell(x.unit.se), cell(x.unit.median), cell(x.unit.min), cell(x.unit.max),
                 std::to_string(x.ratings.n), cell(x.ratings.mean)});
  write_text(dir / "descriptives.csv", csv(d), written);

  const auto& a = r.anova;
  write_text(dir / "anova.csv",
             csv({{"term", "df", "ss", "ms", "f", "p"},
                  {r.config.by, cell(a.df_between), cell(a.ss_between), cell(a.ms_between),
                   cell(a.f), pcell(a.p)},
                  {"Residuals", cell(a.df_within), cell(a.ss_within), cell(a.ms_within), "", ""}}),
             written);

  std::vector<std::vector<std::string>> t{{"a", "b", "diff", "lwr", "upr", "p_adj"}};
  for (const auto& p : r.tukey.pairs)
    t.push_back(
        {r.levels[p.a], r.levels[p.b], cell(p.diff), cell(p.lwr), cell(p.upr), pcell(p.p_adj)});
  write_text(dir / "tukey.csv", csv(t), written);

  std::vector<std::vector<std::string>> m{
      {"term", "df", "ss", "ms", "f", "p", "gg_epsilon", "p_gg", "hf_epsilon", "p_hf"}};
  if (r.repeated) {
    const auto& x = *r.repeated;
    m.push_back({r.config.by, cell(x.df_conditions), cell(x.ss_conditions), cell(x.ms_conditions),
                 cell(x.f), pcell(x.p), cell(x.gg_epsilon), pcell(x.p_gg), cell(x.hf_epsilon),
                 pcell(x.p_hf)});
    m.push_back(
        {"participant", cell(x.df_subjects), cell(x.ss_subjects), "", "", "", "", "", "", ""});
    m.push_back({"Residuals", cell(x.df_error), cell(x.ss_error), cell(x.ms_error), "", "", "", "",
                 "", ""});
  }
  write_text(dir / "repeated_measures.csv", csv(m), written);

  std::vector<std::vector<std::string>> np{{"test", "on", "statistic", "df", "p"}};
  np.push_back({"kruskal_wallis", to_string(r.config.unit), cell(r.kruskal_wallis.statistic),
                cell(r.kruskal_wallis.df), pcell(r.kruskal_wallis.p)});
  if (r.friedman)
    np.push_back({"friedman", "participant_means", cell(r.friedman->statistic),
                  cell(r.friedman->df), pcell(r.friedman->p)});
  write_text(dir / "nonparametric.csv", csv(np), written);

  const auto doc = report_document(r);
  write_text(dir / "report.md", render_markdown(doc), written);
  write_text(dir / "report.html", render_html(doc), written);
  if (figure_fits(r)) {
    const FigureSpec f = figure_spec(r);
    output::write_atomically((dir / "figure.svg").string(),
                             [&](const std::string& temp) { write_figure_svg(f, temp); }, true);
    written.push_back((dir / "figure.svg").string());
    output::write_atomically((dir / "figure.png").string(),
                             [&](const std::string& temp) { write_figure_png(f, temp); }, true);
    written.push_back((dir / "figure.png").string());
  }
  if (r.lmm)
    if (auto items = item_figure_spec(r)) {
      output::write_atomically(
          (dir / "items.svg").string(),
          [&](const std::string& temp) { write_item_figure_svg(*items, temp); }, true);
      written.push_back((dir / "items.svg").string());
      output::write_atomically(
          (dir / "items.png").string(),
          [&](const std::string& temp) { write_item_figure_png(*items, temp); }, true);
      written.push_back((dir / "items.png").string());
    }
  if (r.cues) {
    const CueAnalysis& c = *r.cues;
    std::vector<std::vector<std::string>> cc{{"cue", "n", "r", "p", "rho", "p_rho"}};
    for (const auto& cat : c.categories) cc.front().push_back("median_" + cat);
    for (const auto& q : c.cues) {
      std::vector<std::string> row{q.name,
                                   std::to_string(q.pearson.n),
                                   cell(q.pearson.r),
                                   pcell(q.pearson.p),
                                   cell(q.spearman.r),
                                   pcell(q.spearman.p)};
      for (const auto& [cat, v] : q.medians) row.push_back(cell(v));
      cc.push_back(row);
    }
    write_text(dir / "cues.csv", csv(cc), written);
    if (auto sc = cue_figure_spec(r)) {
      output::write_atomically((dir / "cues.svg").string(),
                               [&](const std::string& temp) { write_scatter_svg(*sc, temp); },
                               true);
      written.push_back((dir / "cues.svg").string());
      output::write_atomically((dir / "cues.png").string(),
                               [&](const std::string& temp) { write_scatter_png(*sc, temp); },
                               true);
      written.push_back((dir / "cues.png").string());
    }
  }
  return written;
}

}  // namespace natlab::analysis
