// The report's section "Can the categories be told apart?": the stimulus set's discriminability
// check (check.json of `natlab stimuli check`, docs/stimulus-check.md), read as plain JSON.
#include <string>

#include "analysis/format.hpp"
#include "analysis/report.hpp"

namespace natlab::analysis {

namespace {

using nlohmann::json;

std::string pair_name(const json& p) {
  const std::string a = p.value("a", ""), b = p.value("b", "");
  return a == "train" ? "control (training- vs test-split clips)" : a + " vs " + b;
}

std::string interval(const json& p) {
  const json& ci = p.at("ci95");
  return "[" + format_fixed(ci.at(0).get<double>(), 2) + ", " +
         format_fixed(ci.at(1).get<double>(), 2) + "]";
}

}  // namespace

json stimulus_check_summary(const json& check) {
  json pairs = json::array();
  auto brief = [](const json& p) {
    json out = p;
    out.erase("features");
    return out;
  };
  for (const auto& p : check.at("pairs")) pairs.push_back(brief(p));
  const json& control = check.at("control");
  return {{"manifest", check.value("manifest", "")},
          {"features", check.value("features", 0)},
          {"options", check.value("options", json::object())},
          {"pairs", pairs},
          {"control", control.value("status", "") == "done" ? brief(control) : control}};
}

void append_check_section(const json& check, std::vector<ReportBlock>& doc) {
  using K = ReportBlock::Kind;
  auto para = [&](std::string t) { doc.push_back({K::paragraph, std::move(t), {}, {}}); };
  doc.push_back({K::heading, "Can the categories be told apart?", {}, {}});
  const json options = check.value("options", json::object());
  para("Every stimulus of the set measured by " + std::to_string(check.value("features", 0)) +
       " per-clip features (bone lengths, root path, feet, speed and jerk, spectrum, joint "
       "angles, odd/even-frame acceleration), and per pair of categories a cross-validated "
       "logistic regression (stratified " +
       std::to_string(options.value("folds", 5)) + "-fold, " +
       std::to_string(options.value("repeats", 10)) +
       " repeats; L2-penalised, standardised features): "
       "its out-of-fold AUC is 0.5 when the features cannot tell the categories apart and 1 when "
       "they always can. The control is the same test on two groups of real clips of the set's "
       "dataset (docs/stimulus-check.md).");
  ReportTable t;
  t.header = {"Pair", "*n*", "AUC", "95 % interval", "Most telling feature", "its AUC"};
  t.align = "lrrrlr";
  std::vector<json> rows(check.at("pairs").begin(), check.at("pairs").end());
  const json& control = check.at("control");
  if (control.value("status", "") == "done") rows.push_back(control);
  for (const auto& p : rows) {
    const std::string a = p.at("a"), b = p.at("b");
    const json& top = p.at("top_features");
    t.rows.push_back({pair_name(p),
                      std::to_string(p.at("n_" + a).get<int>()) + " + " +
                          std::to_string(p.at("n_" + b).get<int>()),
                      format_fixed(p.at("auc").get<double>(), 2), interval(p),
                      top.empty() ? "" : top[0].at("name").get<std::string>(),
                      top.empty() ? "" : format_fixed(top[0].at("folded_auc").get<double>(), 2)});
  }
  doc.push_back({K::table, {}, {}, std::move(t)});
  if (control.value("status", "") != "done")
    para("Control skipped: " + control.value("reason", std::string("no reason given")) + ".");
  for (const auto& p : rows) {
    std::string text = pair_name(p) + ", what gives it away:";
    for (const auto& f : p.at("top_features"))
      text += " " + f.at("sentence").get<std::string>() + ".";
    para(text);
  }
}

}  // namespace natlab::analysis
