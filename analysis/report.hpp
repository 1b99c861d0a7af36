#pragma once
// The files of an analysis, all from one StudyResults:
//   results.json (format "natlab-analysis-results", version 1; schema in docs/analysis.md),
//   descriptives.csv, anova.csv, tukey.csv, repeated_measures.csv, nonparametric.csv,
//   report.md and report.html (tables as a paper writes them), figure.svg and figure.png; with the
//   stimulus set's cues also cues.csv (one row per cue) and cues.svg, cues.png (the cue figure).
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "analysis/study.hpp"

namespace natlab::analysis {

inline constexpr const char* results_format = "natlab-analysis-results";
inline constexpr int results_version = 1;

nlohmann::json to_json(const StudyResults& r);

// What a planned study takes from an analysed one (natlab power --from): from its results.json the
// mean rating per level and, where the linear mixed model was fitted, its SDs (R's VarCorr:
// participant and stimulus intercepts, residual); else the ANOVA's residual SD (sqrt of MS within).
struct FittedEffects {
  std::map<std::string, double> means;  // level → mean of its ratings
  double sd_participant = 0, sd_stimulus = 0, sd_residual = 1;
  bool from_mixed_model = false;  // the SDs are the linear mixed model's
};
// Reads results.json as to_json writes it; throws natlab::Error "PATH: what is wrong".
FittedEffects read_fitted_effects(const std::string& path);

// A small document model rendered both as Markdown and as HTML. In text, *x* is italic.
struct ReportTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string align;  // 'l' or 'r' per column
};
struct ReportBlock {
  enum class Kind { heading, paragraph, table, image } kind;
  std::string text;  // heading or paragraph text, image alt text
  std::string src;   // image source
  ReportTable table;
};
std::vector<ReportBlock> report_document(const StudyResults& r);
// The section "Can the categories be told apart?" from a stimulus set's check.json
// (`natlab stimuli check`, docs/stimulus-check.md), and its summary for results.json (every pair
// and the control without the per-feature lists). report_check.cpp.
void append_check_section(const nlohmann::json& check, std::vector<ReportBlock>& doc);
nlohmann::json stimulus_check_summary(const nlohmann::json& check);
std::string render_markdown(const std::vector<ReportBlock>& doc);
std::string render_html(const std::vector<ReportBlock>& doc);

// Writes every file into `dir` (created if needed); returns the paths written. Throws natlab::Error.
// The files write_report may write into its folder.
std::vector<std::string> report_file_names();
std::vector<std::string> write_report(const StudyResults& r, const std::filesystem::path& dir);

}  // namespace natlab::analysis
