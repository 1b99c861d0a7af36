// The report's "Can the categories be told apart?" (analysis/report_check.cpp) from a check, and
// `natlab analyze --stimuli SET` running the check of a set whose motions are there.
#include <fstream>
#include <random>

#include "analysis/report.hpp"
#include "motion/motion_io.hpp"
#include "real_clips.hpp"
#include "stimuli/stimulus_check.hpp"

namespace natlab {
namespace {

nlohmann::json small_check() {
  const auto& real = test::real_clips();
  std::vector<CheckedStimulus> set;
  std::mt19937_64 rng(2);
  std::normal_distribution<double> z(0, 0.01);
  for (int i = 0; i < 10; ++i) {
    Motion noisy = real[static_cast<std::size_t>(10 + i)];
    for (float& v : noisy.xyz) v += static_cast<float>(z(rng));
    set.push_back({"o" + std::to_string(i), "Orig", real[static_cast<std::size_t>(i)]});
    set.push_back({"g" + std::to_string(i), "Gen", std::move(noisy)});
  }
  StimulusCheckOptions o;
  o.test.repeats = 2;
  return {{"manifest", "SET/manifest.json"},
          {"features", 97},
          {"pairs", compare_categories(set, o)},
          {"control", {{"status", "skipped"}, {"reason", "no dataset found"}}}};
}

TEST(ReportCheck, SectionTableAndSentences) {
  const nlohmann::json check = small_check();
  std::vector<analysis::ReportBlock> doc;
  analysis::append_check_section(check, doc);
  const std::string md = analysis::render_markdown(doc);
  EXPECT_NE(md.find("Can the categories be told apart?"), std::string::npos) << md;
  EXPECT_NE(md.find("| Gen vs Orig |"), std::string::npos) << md;
  EXPECT_NE(md.find("Control skipped: no dataset found."), std::string::npos) << md;
  const std::string sentence = check["pairs"][0]["top_features"][0]["sentence"];
  EXPECT_NE(md.find(sentence), std::string::npos) << md;
  const nlohmann::json summary = analysis::stimulus_check_summary(check);
  EXPECT_FALSE(summary["pairs"][0].contains("features"));  // results.json keeps it short
  EXPECT_EQ(summary["pairs"][0]["auc"], check["pairs"][0]["auc"]);
}

TEST(ReportCheck, AnalyzeWithStimuliRunsTheCheck) {
  test::TempDir d;
  const auto& real = test::real_clips();
  nlohmann::json list = nlohmann::json::array();
  std::string tsv = "participant\tstimulus\tcategory\trating\n";
  for (int i = 0; i < 12; ++i) {
    const std::string id = "s" + std::to_string(i), cat = i % 2 ? "Orig" : "Gen";
    std::filesystem::create_directories(d / "set");
    save_motion_npy(d / ("set/" + id + ".npy"), real[static_cast<std::size_t>(i)]);
    list.push_back({{"id", id},
                    {"category", cat},
                    {"file", id + ".npy"},
                    {"video", id + ".mp4"},
                    {"frames", 240},
                    {"cues", nlohmann::json::object()}});
    for (const char* p : {"p1", "p2"})
      tsv += std::string(p) + "\t" + id + "\t" + cat + "\t" +
             std::to_string(1 + (i * 7 + p[1]) % 5) + "\n";
  }
  std::ofstream(d / "set/manifest.json") << nlohmann::json{
      {"format", "natlab-stimulus-set"},
      {"version", 1},
      {"fps", 60},
      {"dataset", test::shipped_dataset()},
      {"stimuli", list}}.dump(1);
  std::filesystem::create_directories(d / "data/sub-01/beh");
  std::ofstream(d / "data/sub-01/beh/sub-01_task-naturalness_beh.tsv") << tsv;
  auto r = test::run_natlab("analyze " + (d / "data") + " --stimuli " + (d / "set") + " --out " +
                            (d / "report"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream md(d / "report/report.md");
  const std::string text((std::istreambuf_iterator<char>(md)), {});
  EXPECT_NE(text.find("## Can the categories be told apart?"), std::string::npos) << text;
  EXPECT_NE(text.find("control (training- vs test-split clips)"), std::string::npos) << text;
  std::ifstream html(d / "report/report.html");
  const std::string page((std::istreambuf_iterator<char>(html)), {});
  EXPECT_NE(page.find("Can the categories be told apart?"), std::string::npos);
  std::ifstream rj(d / "report/results.json");
  const auto j = nlohmann::json::parse(rj);
  EXPECT_EQ(j["stimulus_check"]["pairs"][0]["a"], "Gen") << j["stimulus_check"].dump(1);
  EXPECT_EQ(j["stimulus_check"]["control"]["status"], "done");
}

}  // namespace
}  // namespace natlab
