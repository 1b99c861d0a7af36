// natlab analyze's ordinal mixed model and natlab power, end to end: the report's section and
// results.json against R, the note where the data cannot support the model (the rest of the
// report still written), power's table, files and its errors.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "r_reference.hpp"
#include "test_support.hpp"

namespace {

using natlab::test::fixture;
using natlab::test::run_natlab;
using natlab::test::TempDir;

std::string read(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

TEST(OrdinalCli, AnalyzeReportsTheOrdinalModel) {
  TempDir out;
  auto r = run_natlab("analyze " + fixture("analysis/clmm-balanced.tsv") + " --out " +
                      out.path.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("ordinal mixed model (clmm): LR chi2(2) = 29.351"), std::string::npos)
      << r.output;
  const auto j = nlohmann::json::parse(read(out / "results.json"));
  const auto& o = j["ordinal_model"];
  ASSERT_TRUE(o.is_object());
  // R: clmm_reference.txt (make_clmm_datasets.R): categoryGen, logLik(m), anova(m0, m)'s LR.
  const auto ref = natlab::test::RReference::read("clmm_reference.txt");
  const auto& b = ref.block("clmm-balanced.tsv: 1350 ratings, 10 participants, 45 stimuli");
  EXPECT_NEAR(o["effects"][0]["estimate"].get<double>(), b.values("coef", 6)[4], 1e-4);
  EXPECT_EQ(o["effects"][0]["name"], "categoryGen");
  EXPECT_EQ(o["thresholds"][0]["name"], "1|2");
  EXPECT_NEAR(o["log_likelihood"].get<double>(), b.values("loglik", 2)[0], 1e-4);
  EXPECT_NEAR(o["lr_test"]["statistic"].get<double>(), b.values("lrt", 3)[0], 1e-4);
  const std::string md = read(out / "report.md");
  const auto thesis = md.find("## One-way ANOVA"), ordinal = md.find("## Ordinal mixed model");
  ASSERT_NE(ordinal, std::string::npos) << md;
  EXPECT_LT(thesis, ordinal);  // the thesis's analysis first
  EXPECT_NE(md.find("Gen stimuli were less likely to be rated natural than Bln stimuli (odds ratio "
                    "0.50, 95 % CI [0.34, 0.75]"),
            std::string::npos)
      << md;
  EXPECT_NE(read(out / "report.html").find("Ordinal mixed model"), std::string::npos);

  TempDir none;
  r = run_natlab("analyze " + fixture("analysis/clmm-balanced.tsv") + " --mixed none --out " +
                 none.path.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(nlohmann::json::parse(read(none / "results.json"))["ordinal_model"].is_null());
  EXPECT_EQ(read(none / "report.md").find("Ordinal mixed model"), std::string::npos);
}

TEST(OrdinalCli, DataThatCannotSupportItGiveANoteAndTheRestOfTheReport) {
  // strong.tsv: 10 participants but 3 stimuli per level; here 2 participants only.
  TempDir d;
  std::ofstream(d / "two.tsv") << "participant\tstimulus\tcategory\trating\n"
                                  "p1\tg1\tGen\t1\np1\tg2\tGen\t2\np1\to1\tOrig\t4\np1\to2\tOrig\t5"
                                  "\np1\tb1\tBln\t3\np1\tb2\tBln\t4\n"
                                  "p2\tg1\tGen\t2\np2\tg2\tGen\t1\np2\to1\tOrig\t5\np2\to2\tOrig\t4"
                                  "\np2\tb1\tBln\t2\np2\tb2\tBln\t3\n";
  auto r = run_natlab("analyze " + (d / "two.tsv") + " --out " + (d / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string note =
      "The ordinal mixed model (clmm) was not fitted: needs at least 3 participants (a random "
      "effect needs 3 levels, as in R's clmm); got 2.";
  EXPECT_NE(r.output.find(note), std::string::npos) << r.output;
  const std::string md = read(d / "out/report.md");
  EXPECT_NE(md.find(note), std::string::npos) << md;
  EXPECT_NE(md.find("## Tukey's HSD"), std::string::npos);
  EXPECT_TRUE(nlohmann::json::parse(read(d / "out/results.json"))["ordinal_model"].is_null());
}

TEST(PowerCli, PrintsPowerAndWritesItsFiles) {
  TempDir out;
  const std::string protocol = std::string(NATLAB_TEST_DATA) + "/../../protocols/naturalness.toml";
  auto r = run_natlab("power " + protocol +
                      " --effect Gen=-1.0 --participants 3,6 --simulations 200 --seed 4 --out " +
                      out.path.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("stimuli Bln 15, Gen 15, Orig 15, 3 repetitions, ratings 1\u20135"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("participants  ratings   ANOVA"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("           3      405"), std::string::npos) << r.output;
  for (const char* f : {"power.json", "power.csv", "power.svg", "power.png"})
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  const auto j = nlohmann::json::parse(read(out / "power.json"));
  EXPECT_EQ(j["format"], "natlab-power-results");
  EXPECT_EQ(j["design"]["stimuli"], nlohmann::json({15, 15, 15}));
  EXPECT_GT(j["points"][1]["anova"]["power"].get<double>(),
            0.9);  // a 1-point difference, 810 ratings

  // The exact check from the command line: continuous ratings, residual noise only.
  r = run_natlab(
      "power " + protocol +
      " --effect Gen=-0.2 --participants 2 --simulations 2000 --continuous --analyses anova");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("ANOVA (exact)"), std::string::npos) << r.output;
}

TEST(PowerCli, FromResultsJson) {
  TempDir out;
  ASSERT_EQ(
      run_natlab("analyze " + fixture("analysis/clmm-balanced.tsv") + " --out " + out.path.string())
          .exit_code,
      0);
  const std::string protocol = std::string(NATLAB_TEST_DATA) + "/../../protocols/naturalness.toml";
  auto r = run_natlab("power " + protocol + " --from " + (out / "results.json") +
                      " --participants 4 --simulations 50");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("assumed: mean rating Bln 2.80, Gen 2.37, Orig 3.18"), std::string::npos)
      << r.output;
  // The SDs: the linear mixed model's variance components where results.json has them.
  const auto j = nlohmann::json::parse(read(out / "results.json"));
  if (j.contains("linear_mixed_model") && j["linear_mixed_model"].is_object()) {
    EXPECT_NE(
        r.output.find("SDs of participants, stimuli and residual from the linear mixed model"),
        std::string::npos)
        << r.output;
    double sd_p = 0;
    for (const auto& v : j["linear_mixed_model"]["variance_components"])
      if (v["group"] == "participant") sd_p = v["sd"].get<double>();
    char expect[64];
    std::snprintf(expect, sizeof expect, "SD participant %.2f", sd_p);
    EXPECT_NE(r.output.find(expect), std::string::npos) << expect << "\n" << r.output;
  }
}

TEST(PowerCli, BadInputIsAClearError) {
  TempDir d;
  const std::string protocol = std::string(NATLAB_TEST_DATA) + "/../../protocols/naturalness.toml";
  struct Case {
    std::string args, message;
  };
  std::ofstream(d / "typo.toml") << "version = 1\n[sesion]\nrepetitions = 2\n";
  std::ofstream(d / "session.toml") << "[session]\nrepetition = 2\n";
  const std::vector<Case> cases = {
      {"power " + (d / "typo.toml") + " --effect Gen=-1", "typo.toml:2: sesion: unknown key"},
      {"power " + (d / "session.toml") + " --effect Gen=-1", "repetition"},
      {"power " + protocol + " --effect Gen=-1 --participants ,",
       "natlab: error: --participants: the list is empty"},
      {"power " + protocol + " --effect Gen=-1 --simulations 0",
       "natlab: error: power: the number of simulations must be at least 1, not 0"},
      {"power " + protocol + " --effect Gem=-1",
       "natlab: error: --effect: no level 'Gem' in the protocol's design (levels: Bln, Gen, Orig)"},
      {"power " + protocol, "natlab: error: no effect to plan for"},
      {"power " + protocol + " --effect Gen=-1 --analyses anova,lmer",
       "natlab: error: --analyses: unknown analysis 'lmer'"},
  };
  for (const auto& c : cases) {
    auto r = run_natlab(c.args);
    EXPECT_EQ(r.exit_code, 1) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
  }
}

}  // namespace
