// natlab analyze / natlab stats end to end, and the reader's errors.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "analysis/format.hpp"
#include "analysis/ratings.hpp"
#include "core/error.hpp"
#include "r_reference.hpp"
#include "test_support.hpp"

namespace {

using natlab::test::fixture;
using natlab::test::run_natlab;
using natlab::test::TempDir;
namespace an = natlab::analysis;

void write(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
}

TEST(AnalyzeCli, WritesEveryFile) {
  TempDir out;
  auto r = run_natlab("analyze " + fixture("analysis/strong.tsv") + " --out " + out.path.string() +
                      " --levels Orig,Gen,Bln");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f :
       {"results.json", "descriptives.csv", "anova.csv", "tukey.csv", "repeated_measures.csv",
        "nonparametric.csv", "report.md", "report.html", "figure.svg", "figure.png"})
    EXPECT_TRUE(std::filesystem::file_size(out / f) > 100) << f;
  std::ifstream in(out / "results.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["format"], "natlab-analysis-results");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["config"]["levels"], nlohmann::json({"Orig", "Gen", "Bln"}));
  EXPECT_EQ(j["tukey"]["pairs"][0]["a"], "Gen");
  EXPECT_EQ(j["tukey"]["pairs"][0]["b"], "Orig");
  // R: r_reference.txt, block strong.tsv (make_datasets.R): TukeyHSD's Orig-Gen diff, aov's F.
  const auto ref = natlab::test::RReference::read("r_reference.txt");
  const auto& strong = ref.block("strong.tsv");
  EXPECT_NEAR(j["tukey"]["pairs"][0]["diff"].get<double>(),
              -strong.rows("tukey", 1, 5)[2].values[0], 1e-12);
  EXPECT_NEAR(j["anova"]["between"]["f"].get<double>(), strong.values("anova", 8)[6], 1e-9);
  std::ifstream md(out / "report.md");
  std::string text((std::istreambuf_iterator<char>(md)), {});
  EXPECT_NE(text.find("*F*(2, 87) = 12.10, *p* < .001"), std::string::npos) << text;
  std::ifstream png(out / "figure.png", std::ios::binary);
  char sig[8];
  png.read(sig, 8);
  EXPECT_EQ(std::string(sig + 1, 3), "PNG");
}

TEST(AnalyzeCli, FolderScanSkipsEventLogsAndOtherTables) {
  TempDir d;
  const std::string head =
      "participant\tsession\ttrial\tstimulus\tcategory\trating\tresponse_time_ms\n";
  write(d / "sub-01/beh/sub-01_task-naturalness_beh.tsv",
        head +
            "sub-01\t1\t1\tGen_1\tGen\t2\t900\nsub-01\t1\t2\tOrig_1\tOrig\t4\t800\n"
            "sub-01\t1\t3\tGen_2\tGen\tn/a\tn/a\nsub-01\t1\t4\tOrig_2\tOrig\t5\t700\n");
  write(d / "sub-02/beh/sub-02_task-naturalness_beh.tsv",
        head +
            "sub-02\t1\t1\tGen_1\tGen\t1\t900\nsub-02\t1\t2\tOrig_1\tOrig\t4\t800\n"
            "sub-02\t1\t3\tGen_2\tGen\t2\t1000\nsub-02\t1\t4\tOrig_2\tOrig\t3\t700\n");
  write(d / "sub-02/beh/sub-02_task-naturalness_events.tsv", "onset\tduration\n0.1\t0.016\n");
  write(d / "participants.tsv", "participant_id\tage\nsub-01\t30\n");
  const an::RatingTable t = an::read_ratings({d.path.string()});
  EXPECT_EQ(t.rows.size(), 7u);
  EXPECT_EQ(t.missing, 1);
  ASSERT_EQ(t.skipped.size(), 1u);
  EXPECT_NE(t.skipped[0].file.find("participants.tsv"), std::string::npos);
  TempDir out;
  auto r = run_natlab("analyze " + d.path.string() + " --out " + out.path.string() +
                      " --unit participant");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("1 n/a"), std::string::npos) << r.output;
}

TEST(AnalyzeCli, ErrorsNameFileAndLine) {
  TempDir d;
  write(d / "bad.tsv",
        "participant\tstimulus\tcategory\trating\ns1\tx\tGen\t3\ns1\ty\tGen\tthree\n");
  write(d / "nocol.csv", "participant,stimulus,category\ns1,x,Gen\n");
  TempDir out;
  auto r = run_natlab("analyze " + (d / "bad.tsv") + " --out " + out.path.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(
      r.output.find("natlab: error: " + (d / "bad.tsv") + ":3: rating 'three' is not a number"),
      std::string::npos)
      << r.output;
  r = run_natlab("analyze " + (d / "nocol.csv") + " --out " + out.path.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find(d / "nocol.csv" + ":1: missing column 'rating'"), std::string::npos)
      << r.output;
  EXPECT_THROW(an::parse_ratings("a\tb\n", "x.tsv", '\t'), natlab::Error);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

// Ratings of 0, -1, 6, 99 or 3.5 on a 1-5 scale were averaged in (F 12.1 became 1.40).
TEST(AnalyzeCli, RatingsOffTheScaleStopOrAreLeftOutAndCounted) {
  TempDir d, out;
  const std::string clean = read_text(fixture("analysis/strong.tsv"));
  write(
      d / "off.tsv",
      clean +
          "sub-99\t1\t1\t1\tGen_01\tGen\t1\t0\t900\nsub-99\t1\t2\t1\tGen_02\tGen\t1\t3.5\t900\n"
          "sub-99\t1\t3\t1\tOrig_01\tOrig\t1\t99\t900\nsub-99\t1\t4\t1\tBln_01\tBln\t1\t-1\t900\n");
  auto r = run_natlab("analyze " + (d / "off.tsv") + " --out " + out.path.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find(d / "off.tsv" + ":92: rating '0' is not a whole number on the 1–5 scale"),
            std::string::npos)
      << r.output;
  r = run_natlab("analyze " + (d / "off.tsv") + " --out " + out.path.string() +
                 " --exclude-out-of-scale");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("4 rating(s) off the scale were left out"), std::string::npos)
      << r.output;
  const auto j = nlohmann::json::parse(read_text(out / "results.json"));
  EXPECT_EQ(j["input"]["n_out_of_scale"], 4);
  EXPECT_EQ(j["input"]["n_ratings"], 90);
  EXPECT_NEAR(
      j["anova"]["between"]["f"].get<double>(),
      natlab::test::RReference::read("r_reference.txt").block("strong.tsv").values("anova", 8)[6],
      1e-9);  // as the clean file (strong.tsv), R's aov F
  // On a 0-100 scale the same values are in range except 3.5 and -1.
  r = run_natlab("analyze " + (d / "off.tsv") + " --out " + out.path.string() + " --scale 0,100");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find(":93: rating '3.5' is not a whole number on the 0–100 scale"),
            std::string::npos)
      << r.output;
  r = run_natlab("analyze " + (d / "off.tsv") + " --out " + out.path.string() + " --scale 5,1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("--scale must be MIN,MAX with MIN < MAX"), std::string::npos) << r.output;
}

// The same file given twice doubled n; a duplicated column silently used the first.
TEST(AnalyzeCli, DuplicateFilesColumnsAndTrialsAreErrors) {
  TempDir d, out;
  const std::string clean = read_text(fixture("analysis/strong.tsv"));
  write(d / "a.tsv", clean);
  write(d / "copy/a.tsv", clean);
  auto r =
      run_natlab("analyze " + (d / "a.tsv") + " " + (d / "a.tsv") + " --out " + out.path.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("'" + (d / "a.tsv") + "' is given twice"), std::string::npos) << r.output;
  r = run_natlab("analyze " + d.path.string() + " --out " + out.path.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("has the same contents as"), std::string::npos) << r.output;

  write(d / "cols.tsv", "participant\tstimulus\tcategory\trating\trating\ns1\tx\tGen\t3\t4\n");
  r = run_natlab("analyze " + (d / "cols.tsv") + " --out " + out.path.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find(d / "cols.tsv" + ":1: column 'rating' appears twice"), std::string::npos)
      << r.output;

  // A session run twice into one file: trial rows repeat (participant, session, stimulus, repetition).
  const std::string second_run = clean.substr(clean.find('\n') + 1, 200);
  write(d / "twice.tsv", clean + second_run.substr(0, second_run.rfind('\n') + 1));
  r = run_natlab("analyze " + (d / "twice.tsv") + " --out " + out.path.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(
      r.output.find(
          d / "twice.tsv" +
          ":92: participant sub-01, session 1, stimulus Bln_01, repetition 1 is already rated at " +
          (d / "twice.tsv") + ":2"),
      std::string::npos)
      << r.output;
}

// A row torn by a kill rejected the whole file; it is left out and named.
TEST(AnalyzeCli, IncompleteRowIsNamedAndLeftOut) {
  TempDir d, out;
  std::string text = read_text(fixture("analysis/strong.tsv"));
  const auto third = text.find('\n', text.find('\n', text.find('\n') + 1) + 1);  // end of line 3
  text.insert(third + 1, "sub-01\t1\t3\t1\tBln\n");
  write(d / "torn.tsv", text);
  auto r = run_natlab("analyze " + (d / "torn.tsv") + " --out " + out.path.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("note: " + (d / "torn.tsv") +
                          ":4: 5 of 9 fields (an incomplete row, left out)"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("90 ratings"), std::string::npos) << r.output;
}

// No variance within any level reported "no significant effect, F = inf".
TEST(AnalyzeCli, RatingsWithoutVarianceWithinLevelsAreDegenerate) {
  TempDir d, out;
  write(d / "flat.tsv",
        "participant\tstimulus\tcategory\trating\ns1\tx\tGen\t2\ns2\tx\tGen\t2\ns1\ty\tOrig\t4\ns2"
        "\ty\tOrig\t4\n");
  auto r = run_natlab("analyze " + (d / "flat.tsv") + " --out " + out.path.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("do not vary within any level of 'category'"), std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(out / "results.json"));
}

// 1,000 levels ran past 120 s and the figure failed in cairo after minutes of work.
TEST(AnalyzeCli, ManyLevelsStayFastAndLeaveOutTheFigure) {
  TempDir d, out;
  std::string text = "participant\tstimulus\tcategory\trating\n";
  for (int level = 0; level < 200; ++level)
    for (int p = 0; p < 3; ++p)
      text += "p" + std::to_string(p) + "\ts" + std::to_string(level) + "\tL" +
              std::to_string(1000 + level) + "\t" + std::to_string(1 + (level * 7 + p * 3) % 5) +
              "\n";
  write(d / "many.tsv", text);
  auto r = run_natlab("analyze " + (d / "many.tsv") + " --out " + out.path.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("... and 19890 more pairs in tukey.csv"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out / "figure.png"));
  EXPECT_EQ(r.output.find("figure.svg"), std::string::npos) << r.output;
  const std::string md = read_text(out / "report.md");
  EXPECT_NE(md.find("Not drawn: 200 levels are more than the 24 a figure can show"),
            std::string::npos);
  EXPECT_NE(md.find("The table shows the first 50 of the 19900 pairs"), std::string::npos);
  const auto j = nlohmann::json::parse(read_text(out / "results.json"));
  EXPECT_EQ(j["tukey"]["pairs"].size(), 19900u);
}

TEST(AnalyzeCli, StimuliAddsTheRatingsAndMotionCuesSection) {
  // A made-up stimulus set of 6 stimuli and two participants' ratings: the faster the planted
  // foot, the lower the rating. The cue x, the mean ratings y and R's cor.test of them: block
  // "cli" of cue_correlations_reference.txt (cue_correlations.R).
  const auto ref = natlab::test::RReference::read("cue_correlations_reference.txt");
  const auto& cli = ref.block("cli");
  const std::vector<double>& x = cli.values("x", 6);
  const int a[] = {5, 4, 4, 3, 2, 1}, b[] = {4, 4, 4, 4, 2, 2};
  for (int i = 0; i < 6; ++i) ASSERT_EQ((a[i] + b[i]) / 2.0, cli.values("y", 6)[i]) << i;
  TempDir d;
  const char* cat[] = {"Orig", "Orig", "Bln", "Bln", "Gen", "Gen"};
  nlohmann::json m = {{"format", "natlab-stimulus-set"},
                      {"stimuli", nlohmann::json::array()},
                      {"spread_mm", {{"Orig", 150.0}, {"Gen", 60.0}}}};
  std::string tsv = "participant\tstimulus\tcategory\trating\n";
  for (int i = 0; i < 6; ++i) {
    const std::string id = "st" + std::to_string(i);
    m["stimuli"].push_back(
        {{"id", id},
         {"category", cat[i]},
         {"cues", {{"planted_foot_speed_m_per_s", x[i]}, {"frozen_frames", 0}}}});
    tsv += "p1\t" + id + "\t" + cat[i] + "\t" + std::to_string(a[i]) + "\n";
    tsv += "p2\t" + id + "\t" + cat[i] + "\t" + std::to_string(b[i]) + "\n";
  }
  write(d / "set/manifest.json", m.dump(2));
  write(d / "data/sub-01/beh/sub-01_task-naturalness_beh.tsv", tsv);
  TempDir out;
  auto r = run_natlab("analyze " + (d / "data") + " --stimuli " + (d / "set") + " --out " +
                      out.path.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("Planted-foot speed (m/s): r = -0.983"), std::string::npos) << r.output;
  for (const char* f : {"cues.csv", "cues.svg", "cues.png"})
    EXPECT_TRUE(std::filesystem::file_size(out / f) > 100) << f;
  std::ifstream in(out / "results.json");
  const auto j = nlohmann::json::parse(in);
  const auto& c = j["motion_cues"];
  ASSERT_TRUE(c.is_object()) << j.dump(2);
  EXPECT_EQ(c["n_stimuli"], 6);
  EXPECT_EQ(c["strongest"], "planted_foot_speed_m_per_s");
  EXPECT_EQ(c["figure"], "cues.svg");
  EXPECT_NEAR(c["cues"][0]["pearson"]["r"].get<double>(), cli.values("pearson", 4)[0], 1e-12);
  EXPECT_NEAR(c["cues"][0]["pearson"]["p"].get<double>(), cli.values("pearson", 4)[3], 1e-12);
  EXPECT_NEAR(c["cues"][0]["spearman"]["r"].get<double>(), cli.values("spearman", 2)[0], 1e-12);
  EXPECT_TRUE(c["cues"][1]["pearson"]["r"].is_null());  // frozen frames never vary here
  EXPECT_DOUBLE_EQ(c["cues"][0]["medians"]["Gen"].get<double>(), 0.35);
  EXPECT_DOUBLE_EQ(c["spread_mm"]["Orig"].get<double>(), 150.0);
  for (const char* report : {"report.md", "report.html"}) {
    std::ifstream rin(out / report);
    const std::string text((std::istreambuf_iterator<char>(rin)), {});
    EXPECT_NE(text.find("Ratings and motion cues"), std::string::npos) << report;
    EXPECT_NE(text.find("Planted-foot speed (m/s)"), std::string::npos) << report;
    EXPECT_NE(text.find("cues.svg"), std::string::npos) << report;
    EXPECT_NE(text.find("Orig 150 mm"), std::string::npos) << report;
  }
  // The session file names the set: found without --stimuli.
  write(d / "data/sub-01/beh/sub-01_task-naturalness_run-1_session.json",
        nlohmann::json{{"stimuli_dir", d / "set"}}.dump());
  TempDir out2;
  r = run_natlab("analyze " + (d / "data") + " --out " + out2.path.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("named by the session files"), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(out2 / "cues.svg"));
  // Without a stimulus set: no section, a one-line note.
  std::filesystem::remove(d / "data/sub-01/beh/sub-01_task-naturalness_run-1_session.json");
  TempDir out3;
  r = run_natlab("analyze " + (d / "data") + " --out " + out3.path.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream rin(out3 / "report.md");
  const std::string text((std::istreambuf_iterator<char>(rin)), {});
  EXPECT_EQ(text.find("## Ratings and motion cues"), std::string::npos);
  EXPECT_NE(text.find("the section on ratings and motion cues is omitted"), std::string::npos)
      << text;
  EXPECT_FALSE(std::filesystem::exists(out3 / "cues.svg"));
  // A wrong folder is an error.
  r = run_natlab("analyze " + (d / "data") + " --stimuli " + (d / "nowhere") + " --out " +
                 out3.path.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("manifest"), std::string::npos) << r.output;
}

TEST(StatsCli, PtukeyAndQtukey) {
  // R: ptukey(3.5, 3, 10) = 0.92289668916, qtukey(0.95, 3, Inf) = 3.3144981, ptukey(8, 3, 27, lower = FALSE) = 1.5299290e-05
  auto r = run_natlab("stats ptukey 3.5 3 10");
  EXPECT_EQ(r.output, "0.9228966892\n");
  r = run_natlab("stats qtukey 0.95 3 inf");
  EXPECT_EQ(r.output.substr(0, 7), "3.31449");
  r = run_natlab("stats ptukey 8 3 27 --upper");
  EXPECT_EQ(r.output.substr(0, 7), "1.52992");
  r = run_natlab("stats ptukey 1 1 10");
  EXPECT_EQ(r.exit_code, 1);
  // 1e15 df ended in "unexpected error", 1e308 printed -nan, q = 1e5 gave 1.4e-6.
  EXPECT_EQ(run_natlab("stats ptukey 3.5 3 1e15").output, "0.9644429581\n");
  EXPECT_EQ(run_natlab("stats ptukey 3.5 3 1e308").output, "0.9644429581\n");
  EXPECT_EQ(run_natlab("stats ptukey 1e5 3 27").output, "1\n");
}

TEST(Format, PValuesNeverZero) {
  EXPECT_EQ(an::format_p(0.0), "< 1e-16");
  EXPECT_EQ(an::format_p(3e-20), "< 1e-16");
  EXPECT_EQ(an::format_p(0.0123), "0.0123");
  EXPECT_EQ(an::apa_p(0.0004), "p < .001");
  EXPECT_EQ(an::apa_p(0.0234), "p = .023");
  EXPECT_EQ(an::stars(0.0004), "***");
  EXPECT_EQ(an::stars(0.004), "**");
  EXPECT_EQ(an::stars(0.04), "*");
  EXPECT_EQ(an::stars(0.06), "");
}

}  // namespace

// Outputs never destroy inputs.
TEST(AnalyzeCli, OutputNeverOverwritesAnInput) {
  TempDir d;
  write(d / "report.md", read_text(fixture("analysis/strong.tsv")));  // any name is read as TSV
  auto r = run_natlab("analyze " + (d / "report.md") + " --out " + d.path.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("would overwrite the input " + (d / "report.md")), std::string::npos)
      << r.output;
  EXPECT_EQ(read_text(d / "report.md"), read_text(fixture("analysis/strong.tsv")));
  EXPECT_FALSE(std::filesystem::exists(d / "results.json"));
}

// Found by scripts/robustness-sweep.py: strtod read '0x3' as 3, and a fifo as input hung.
TEST(AnalyzeCli, HexRatingsAndFifosAreErrors) {
  TempDir d, out;
  write(d / "hex.tsv",
        "participant\tstimulus\tcategory\trating\ns1\tx\tGen\t0x3\ns2\ty\tOrig\t4\n");
  auto r = run_natlab("analyze " + (d / "hex.tsv") + " --out " + out.path.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find(d / "hex.tsv" + ":2: rating '0x3' is not a number"), std::string::npos)
      << r.output;
  ASSERT_EQ(mkfifo((d / "fifo.tsv").c_str(), 0644), 0);
  r = run_natlab("analyze " + (d / "fifo.tsv") + " --out " + out.path.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("not a regular file"), std::string::npos) << r.output;
}
