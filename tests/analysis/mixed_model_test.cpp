// The linear mixed model (analysis/mixed_model.hpp) against R 4.2.2 with lme4 1.1-31, lmerTest
// 3.1-3 and emmeans 1.8.4-1 (Debian's r-cran-* packages). The expected values are read from
// tests/data/analysis/lmm_reference.txt, printed by make_lmm_datasets.R beside it (which also
// writes the data sets lmm-*.tsv in the study app's layout); R is not needed to run the tests.
//
// Tolerances (relative, |a - b| / |b|; absolute where R's value is 0): estimates, SEs, variance
// components, theta and the REML criterion 1e-5; df and F 1e-4; p-values 1e-4 absolute. For the
// models of intercepts natlab follows lme4's optimiser path step by step (same start, same BOBYQA,
// same stopping rules), so they agree to ~1e-9. With random slopes the path of 7 parameters drifts
// apart after some 40 steps through rounding in the last digit, and natlab goes on to the optimum
// itself (LmmOptions::polish_slopes); R's default fit stops ~4e-5 short of it in theta (lmer
// with its defaults against lmer with the tight control below), so that comparison is made to
// 1e-4, and the one with R's fit to the optimum itself ("tight") to 1e-5.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "analysis/mixed_model.hpp"
#include "analysis/ratings.hpp"
#include "analysis/report.hpp"
#include "analysis/study.hpp"
#include "core/error.hpp"
#include "r_reference.hpp"
#include "test_support.hpp"

namespace {

using namespace natlab::analysis;

const char* const kIntercepts = "rating ~ category + (1 | participant) + (1 | stimulus)";
const char* const kSlopes = "rating ~ category + (1 + category | participant) + (1 | stimulus)";

struct LmmReference {
  std::string file;
  bool slopes = false, tight = false;
  std::vector<double> theta;
  double reml = 0, sigma = 0;
  bool singular = false;
  std::vector<std::tuple<std::string, std::string, std::string, double, double>>
      vc;                                                            // grp, var1, var2, vcov, sdcor
  std::vector<std::pair<std::string, std::array<double, 5>>> fixed;  // estimate, SE, df, t, p
  std::array<double, 6> anova{};                                     // SS, MS, NumDF, DenDF, F, p
  std::vector<std::pair<std::string, std::array<double, 3>>> emm;    // emmean, SE, df
  std::vector<std::pair<std::string, std::array<double, 5>>> contrasts;  // estimate, SE, df, t, p
};

template <std::size_t N>
std::array<double, N> array_of(const std::vector<double>& v) {
  std::array<double, N> a{};
  std::copy_n(v.begin(), N, a.begin());
  return a;
}

// The block of lmm_reference.txt for `file` and the model, as make_lmm_datasets.R fits it:
//   d <- read.delim(file, na.strings = "n/a"); d <- d[!is.na(d$rating), ]; d$category <- factor(d$category)
//   m <- lmerTest::lmer(rating ~ category + (1 | participant) + (1 | stimulus), data = d)
//     (slopes: (1 + category | participant); tight: control = lmerControl(optCtrl =
//     list(xtol_rel = 1e-13, xtol_abs = 1e-13, ftol_abs = 1e-14)))
//   getME(m, "theta"); REMLcrit(m); sigma(m); isSingular(m); as.data.frame(VarCorr(m))
//   coef(summary(m)); anova(m); emmeans(m, pairwise ~ category, lmer.df = "satterthwaite")
LmmReference lmm_reference(const std::string& file, bool slopes, bool tight) {
  static const auto ref = natlab::test::RReference::read("lmm_reference.txt");
  const auto& b = ref.block(file + ", " + (slopes ? kSlopes : kIntercepts) +
                            (tight ? ", control = tight" : ""));
  LmmReference r;
  r.file = file;
  r.slopes = slopes;
  r.tight = tight;
  r.theta = b.values("theta", slopes ? 7 : 2);
  r.reml = b.value("reml");
  r.sigma = b.value("sigma");
  r.singular = b.flag("singular");
  for (const auto& v : b.rows("vc", 3, 2))
    r.vc.emplace_back(v.labels[0], v.labels[1], v.labels[2], v.values[0], v.values[1]);
  for (const auto& v : b.rows("fixed", 1, 5))
    r.fixed.push_back({v.labels[0], array_of<5>(v.values)});
  r.anova = array_of<6>(b.values("anova", 6));
  for (const auto& v : b.rows("emm", 1, 3)) r.emm.push_back({v.labels[0], array_of<3>(v.values)});
  for (const auto& v : b.rows("contrast", 1, 5))
    r.contrasts.push_back({v.labels[0], array_of<5>(v.values)});
  return r;
}

// Relative difference, or absolute where the reference is 0.
double rel(double got, double want) {
  return want == 0 ? std::abs(got) : std::abs(got - want) / std::abs(want);
}

struct Worst {
  std::string what;
  double value = 0;
  void add(const std::string& name, double d) {
    if (d > value || what.empty()) {
      value = d;
      what = name;
    }
  }
};

LinearMixedModel fit(const LmmReference& ref) {
  const RatingTable table = read_ratings({natlab::test::fixture("analysis/" + ref.file)});
  std::set<std::string> levels;
  for (const auto& r : table.rows) levels.insert(r.group);
  LmmOptions o;
  o.random_slopes = ref.slopes;
  if (ref.tight) {
    o.xtol_rel = 1e-13;
    o.xtol_abs = 1e-13;
    o.ftol_abs = 1e-14;
  }
  return fit_lmm(table, {levels.begin(), levels.end()}, o);
}

struct LmmCase {
  const char* name;
  const char* file;
  bool slopes, tight;
};

// How gtest names a case in its output (else it prints the struct's bytes).
void PrintTo(const LmmCase& c, std::ostream* os) {
  *os << c.file << (c.slopes ? " slopes" : "") << (c.tight ? " tight" : "");
}

class MixedModelAgainstR : public ::testing::TestWithParam<LmmCase> {};

TEST_P(MixedModelAgainstR, EveryNumberMatches) {
  const LmmReference ref = lmm_reference(GetParam().file, GetParam().slopes, GetParam().tight);
  const LinearMixedModel m = fit(ref);
  // The default fit with random slopes follows its own path to the optimum (see the top).
  const double tol = ref.slopes && !ref.tight ? 1e-4 : 1e-5, tol_df = 1e-4, tol_p = 1e-4;
  Worst est, se, vc, df, f, p, p_rel;
  EXPECT_EQ(m.singular, ref.singular);
  ASSERT_EQ(m.theta.size(), ref.theta.size());
  for (std::size_t i = 0; i < ref.theta.size(); ++i) {
    EXPECT_NEAR(m.theta[i], ref.theta[i], tol * std::max(std::abs(ref.theta[i]), 1e-3))
        << "theta " << i;
    vc.add("theta", rel(m.theta[i], ref.theta[i]));
  }
  EXPECT_NEAR(m.reml, ref.reml, 1e-5 * ref.reml);
  vc.add("REML", rel(m.reml, ref.reml));
  EXPECT_NEAR(m.sigma, ref.sigma, tol * ref.sigma);
  ASSERT_EQ(m.variances.size(), ref.vc.size());
  for (std::size_t i = 0; i < ref.vc.size(); ++i) {
    const auto& [grp, v1, v2, vcov, sdcor] = ref.vc[i];
    const auto& g = m.variances[i];
    EXPECT_EQ(g.group, grp);
    EXPECT_EQ(g.var1, v1 == "NA" ? "" : v1);
    EXPECT_EQ(g.var2, v2);
    const std::string name = grp + " " + v1 + " " + v2;
    EXPECT_NEAR(g.vcov, vcov, tol * std::max(std::abs(vcov), 1e-3)) << name;
    EXPECT_NEAR(g.sdcor, sdcor, tol * std::max(std::abs(sdcor), 1e-3)) << name;
    vc.add(name + " vcov", rel(g.vcov, vcov));
    vc.add(name + " sdcor", rel(g.sdcor, sdcor));
  }
  ASSERT_EQ(m.fixed.size(), ref.fixed.size());
  for (std::size_t i = 0; i < ref.fixed.size(); ++i) {
    const auto& [name, x] = ref.fixed[i];
    const auto& g = m.fixed[i];
    EXPECT_EQ(g.name, name);
    EXPECT_NEAR(g.estimate, x[0], tol * std::abs(x[0])) << name;
    EXPECT_NEAR(g.se, x[1], tol * x[1]) << name;
    EXPECT_NEAR(g.df, x[2], tol_df * x[2]) << name;
    EXPECT_NEAR(g.t, x[3], tol * std::abs(x[3])) << name;
    EXPECT_NEAR(g.p, x[4], tol_p) << name;
    est.add(name, rel(g.estimate, x[0]));
    est.add(name + " t", rel(g.t, x[3]));
    se.add(name, rel(g.se, x[1]));
    df.add(name, rel(g.df, x[2]));
    p.add(name, std::abs(g.p - x[4]));
    p_rel.add(name, rel(g.p, x[4]));
  }
  const auto& a = m.anova;
  EXPECT_EQ(a.num_df, ref.anova[2]);
  EXPECT_NEAR(a.den_df, ref.anova[3], tol_df * ref.anova[3]);
  EXPECT_NEAR(a.f, ref.anova[4], tol_df * ref.anova[4]);
  EXPECT_NEAR(a.sum_sq, ref.anova[0], tol_df * ref.anova[0]);
  EXPECT_NEAR(a.mean_sq, ref.anova[1], tol_df * ref.anova[1]);
  EXPECT_NEAR(a.p, ref.anova[5], tol_p);
  df.add("F test", rel(a.den_df, ref.anova[3]));
  f.add("F", rel(a.f, ref.anova[4]));
  f.add("Sum Sq", rel(a.sum_sq, ref.anova[0]));
  p.add("F test", std::abs(a.p - ref.anova[5]));
  p_rel.add("F test", rel(a.p, ref.anova[5]));
  ASSERT_EQ(m.means.size(), ref.emm.size());
  for (std::size_t i = 0; i < ref.emm.size(); ++i) {
    const auto& [level, x] = ref.emm[i];
    const auto& g = m.means[i];
    EXPECT_EQ(g.level, level);
    EXPECT_NEAR(g.emmean, x[0], tol * x[0]) << level;
    EXPECT_NEAR(g.se, x[1], tol * x[1]) << level;
    EXPECT_NEAR(g.df, x[2], tol_df * x[2]) << level;
    est.add("emmean " + level, rel(g.emmean, x[0]));
    se.add("emmean " + level, rel(g.se, x[1]));
    df.add("emmean " + level, rel(g.df, x[2]));
  }
  ASSERT_EQ(m.contrasts.size(), ref.contrasts.size());
  for (std::size_t i = 0; i < ref.contrasts.size(); ++i) {
    const auto& [name, x] = ref.contrasts[i];
    const auto& g = m.contrasts[i];
    EXPECT_EQ(m.levels[g.a] + " - " + m.levels[g.b], name);
    EXPECT_NEAR(g.estimate, x[0], tol * std::abs(x[0])) << name;
    EXPECT_NEAR(g.se, x[1], tol * x[1]) << name;
    EXPECT_NEAR(g.df, x[2], tol_df * x[2]) << name;
    EXPECT_NEAR(g.t, x[3], tol * std::abs(x[3])) << name;
    EXPECT_NEAR(g.p, x[4], tol_p) << name;
    est.add(name, rel(g.estimate, x[0]));
    est.add(name + " t", rel(g.t, x[3]));
    se.add(name, rel(g.se, x[1]));
    df.add(name, rel(g.df, x[2]));
    p.add(name, std::abs(g.p - x[4]));
    p_rel.add(name, rel(g.p, x[4]));
  }
  // The agreement figures of docs/analysis.md.
  std::printf(
      "[ lmm vs R ] %s%s%s: max rel. diff estimates/t %.1e (%s), SE %.1e (%s), variance "
      "components/theta/REML %.1e (%s), "
      "df %.1e (%s), F %.1e; p abs. %.1e (rel. %.1e)\n",
      ref.file.c_str(), ref.slopes ? " slopes" : "", ref.tight ? " tight" : "", est.value,
      est.what.c_str(), se.value, se.what.c_str(), vc.value, vc.what.c_str(), df.value,
      df.what.c_str(), f.value, p.value, p_rel.value);
}

INSTANTIATE_TEST_SUITE_P(DataSets, MixedModelAgainstR,
                         ::testing::Values(LmmCase{"Balanced", "lmm-balanced.tsv", false, false},
                                           LmmCase{"Unbalanced", "lmm-unbalanced.tsv", false,
                                                   false},
                                           LmmCase{"Singular", "lmm-singular.tsv", false, false},
                                           LmmCase{"Slopes", "lmm-slopes.tsv", true, false},
                                           LmmCase{"SlopesTight", "lmm-slopes.tsv", true, true}),
                         [](const auto& info) { return std::string(info.param.name); });

// The balanced data with random slopes: a singular fit (a correlation at -1, a slope SD near 0)
// whose optimum is flat along the singular directions, so theta and the tiny SDs are not
// determined; the REML criterion, the fixed effects and the singular verdict are.
TEST(MixedModelAgainstR, BalancedSlopesIsSingular) {
  const LmmReference ref = lmm_reference("lmm-balanced.tsv", true, false);
  const LinearMixedModel m = fit(ref);
  EXPECT_TRUE(m.singular);
  EXPECT_FALSE(m.singular_terms.empty());
  EXPECT_NEAR(m.reml, ref.reml, 1e-8 * ref.reml);
  for (std::size_t i = 0; i < ref.fixed.size(); ++i)
    EXPECT_NEAR(m.fixed[i].estimate, ref.fixed[i].second[0], 1e-8);
  EXPECT_NEAR(m.anova.f, ref.anova[4], 1e-3 * ref.anova[4]);
}

TEST(MixedModelAgainstR, SingularNamesTheTerm) {
  const LinearMixedModel m = fit(lmm_reference("lmm-singular.tsv", false, false));
  ASSERT_EQ(m.singular_terms.size(), 1u);
  EXPECT_EQ(m.singular_terms[0], "participant.(Intercept)");
  EXPECT_EQ(m.theta[1], 0.0);
  EXPECT_EQ(m.theta_names[0], "stimulus.(Intercept)");  // lme4's order: more levels first
}

RatingTable table_of(
    const std::vector<std::tuple<const char*, const char*, const char*, double>>& rows) {
  RatingTable t;
  for (const auto& [p, s, g, v] : rows) t.rows.push_back({p, s, g, v, "", "", ""});
  return t;
}

TEST(MixedModelBadInput, NamesTheProblem) {
  const std::vector<std::string> two{"A", "B"};
  EXPECT_THROW_MSG(fit_lmm(table_of({{"p1", "a1", "A", 1}, {"p2", "a1", "A", 2}}), {"A"}),
                   "only 1 level of 'category': the mixed model needs at least 2 to compare");
  EXPECT_THROW_MSG(fit_lmm(table_of({{"p1", "a1", "A", 1},
                                     {"p1", "a2", "A", 2},
                                     {"p1", "b1", "B", 3},
                                     {"p1", "b2", "B", 4}}),
                           two),
                   "ratings from only 1 participant: the participant variance cannot be estimated "
                   "(the mixed model needs at least 2)");
  EXPECT_THROW_MSG(fit_lmm(table_of({{"p1", "a1", "A", 1},
                                     {"p2", "a1", "A", 2},
                                     {"p1", "b1", "B", 3},
                                     {"p2", "b1", "B", 5}}),
                           two),
                   "each level of 'category' has only one stimulus: the stimulus variance cannot "
                   "be told apart from the category effect");
  EXPECT_THROW_MSG(fit_lmm(table_of({{"p1", "a1", "A", 3},
                                     {"p2", "a2", "A", 3},
                                     {"p1", "b1", "B", 3},
                                     {"p2", "b2", "B", 3}}),
                           two),
                   "all 4 ratings are equal (3): there is no variance to model");
  EXPECT_THROW_MSG(fit_lmm(table_of({{"p1", "a1", "A", 1},
                                     {"p2", "a2", "A", 2},
                                     {"p1", "b1", "B", 3},
                                     {"p2", "b2", "B", 4}}),
                           two),
                   "every rating has its own stimulus: the stimulus variance cannot be told apart "
                   "from the residual");
}

// A design of 200 participants x 135 ratings (the benchmark's) fits, and gives the same answer
// whichever term is eliminated first (here participants: 200 x 1 > 45 x 1 random effects).
TEST(MixedModelLarge, TwoHundredParticipants) {
  RatingTable t;
  unsigned state = 7;
  auto uniform = [&] {
    state = state * 1103515245u + 12345u;
    return ((state >> 8) & 0xffff) / 65536.0;
  };
  const char* cats[] = {"Bln", "Gen", "Orig"};
  std::vector<double> stim(45), part(200);
  for (auto& s : stim) s = uniform() - 0.5;
  for (auto& p : part) p = uniform() - 0.5;
  for (int p = 0; p < 200; ++p)
    for (int rep = 0; rep < 3; ++rep)
      for (int s = 0; s < 45; ++s) {
        const double mu =
            3 + (s / 15 == 1 ? -0.7 : 0.0) + stim[s] + part[p] + 2 * (uniform() - 0.5);
        t.rows.push_back({"p" + std::to_string(p), "s" + std::to_string(s), cats[s / 15],
                          std::min(5.0, std::max(1.0, std::round(mu))), "", "", ""});
      }
  const LinearMixedModel m = fit_lmm(t, {"Bln", "Gen", "Orig"});
  EXPECT_EQ(m.n_obs, 27000u);
  EXPECT_EQ(m.theta_names[0], "participant.(Intercept)");
  EXPECT_FALSE(m.singular);
  EXPECT_NEAR(m.fixed[1].estimate, -0.7, 0.2);
  EXPECT_GT(m.anova.den_df, 30);
  EXPECT_LT(m.anova.den_df, 50);
}

// natlab analyze's part: the section follows the thesis's analysis in report.md, results.json has
// the model, the item figure is written; data that cannot support the model leave a note naming
// the problem and the rest of the report.
std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(MixedModelReport, SectionAfterTheThesisAnalysis) {
  const RatingTable table = read_ratings({natlab::test::fixture("analysis/lmm-balanced.tsv")});
  StudyConfig config;
  config.ordinal_model = false;
  const StudyResults r = analyze_study(table, config);
  ASSERT_TRUE(r.lmm);
  EXPECT_EQ(r.stimulus_means.size(), 45u);
  const auto dir = std::filesystem::path(::testing::TempDir()) / "natlab-lmm-report";
  std::filesystem::remove_all(dir);
  write_report(r, dir);
  const std::string md = slurp(dir / "report.md");
  const auto anova = md.find("## One-way ANOVA"), lmm = md.find("## Linear mixed model");
  ASSERT_NE(lmm, std::string::npos);
  EXPECT_LT(anova, lmm);
  EXPECT_NE(md.find("*F*(2, 42.00) = 66.03, *p* < .001"), std::string::npos);
  EXPECT_NE(md.find("| Bln \u2212 Gen | 0.731 | 0.110 | 42.00 | 6.67 | 1.3e-07 |"),
            std::string::npos);
  EXPECT_NE(md.find("![Mean rating per stimulus by category](items.svg)"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "items.svg"));
  EXPECT_TRUE(std::filesystem::exists(dir / "items.png"));
  const auto j = nlohmann::json::parse(slurp(dir / "results.json"));
  const auto& m = j.at("linear_mixed_model");
  EXPECT_EQ(m.at("formula"), "rating ~ category + (1 | participant) + (1 | stimulus)");
  const LmmReference ref =
      lmm_reference("lmm-balanced.tsv", false, false);  // REMLcrit(m), anova(m)
  EXPECT_NEAR(m.at("reml_criterion").get<double>(), ref.reml, 1e-6);
  EXPECT_NEAR(m.at("anova").at("den_df").get<double>(), ref.anova[3], 1e-4);
  EXPECT_EQ(m.at("contrasts").size(), 3u);
  EXPECT_EQ(m.at("singular"), false);
  EXPECT_EQ(j.at("stimulus_means").size(), 45u);
  std::filesystem::remove_all(dir);
}

TEST(MixedModelReport, SingularFitIsSaid) {
  const RatingTable table = read_ratings({natlab::test::fixture("analysis/lmm-singular.tsv")});
  StudyConfig config;
  config.ordinal_model = false;
  const StudyResults r = analyze_study(table, config);
  ASSERT_TRUE(r.lmm);
  const std::string md = render_markdown(report_document(r));
  EXPECT_NE(
      md.find("The fit is singular (lme4's isSingular, tolerance 1e-4: participant.(Intercept))"),
      std::string::npos);
  bool noted = false;
  for (const auto& n : r.notes) noted = noted || n.find("singular") != std::string::npos;
  EXPECT_TRUE(noted);
}

TEST(MixedModelReport, UnsupportedDataLeaveANoteAndTheRest) {
  // One stimulus per level: the thesis's analysis runs, the mixed model cannot.
  RatingTable t;
  const char* parts[] = {"p1", "p2", "p3"};
  int v = 0;
  for (const char* p : parts)
    for (const char* g : {"A", "B"})
      for (int rep = 0; rep < 3; ++rep)
        t.rows.push_back({p, std::string("s") + g, g, double(1 + (v++ * 7) % 5), "", "", ""});
  StudyConfig config;
  config.ordinal_model = false;
  const StudyResults r = analyze_study(t, config);
  EXPECT_FALSE(r.lmm);
  bool noted = false;
  for (const auto& n : r.notes)
    noted = noted || n == "The linear mixed model (lmer) was not fitted: each level of 'category' "
                          "has only one stimulus: the stimulus "
                          "variance cannot be told apart from the category effect.";
  EXPECT_TRUE(noted);
  const std::string md = render_markdown(report_document(r));
  EXPECT_NE(md.find("## One-way ANOVA"), std::string::npos);
  EXPECT_EQ(md.find("## Linear mixed model"), std::string::npos);
  config.linear_model = false;
  EXPECT_FALSE(analyze_study(t, config).lmm);
}

// One participant per source (lab against online, each with stimuli of its own;
// tests/data/analysis/lmm-no-error-df.tsv, Python's random.seed(3) ratings): the fit puts the
// level means' Satterthwaite df at 0. The report says NA for their CIs instead of stopping with
// boost's overflow error, as `natlab analyze --by source` did.
TEST(MixedModelCli, NoErrorDfGivesNoIntervalNotAnError) {
  natlab::test::TempDir out;
  const std::string data = natlab::test::fixture("analysis/lmm-no-error-df.tsv");
  auto r = natlab::test::run_natlab("analyze " + data + " --by source --mixed lmm --out " +
                                    out.path.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string md = slurp(out.path / "report.md");
  EXPECT_NE(md.find("| lab | 3.383 | 0.370 | 0.00 | [NA, NA] |"), std::string::npos) << md;
}

TEST(MixedModelReport, RandomSlopes) {
  const RatingTable table = read_ratings({natlab::test::fixture("analysis/lmm-slopes.tsv")});
  StudyConfig config;
  config.ordinal_model = false;
  config.random_slopes = true;
  const StudyResults r = analyze_study(table, config);
  ASSERT_TRUE(r.lmm);
  EXPECT_EQ(r.lmm->formula, "rating ~ category + (1 + category | participant) + (1 | stimulus)");
  EXPECT_EQ(r.lmm->theta.size(), 7u);
  const std::string md = render_markdown(report_document(r));
  EXPECT_NE(md.find("| participant | categoryGen | "), std::string::npos);
}

// The command line: --mixed lmm fits only the linear model, --random-slopes adds the slopes (a
// singular fit on the balanced data, said on the terminal), --mixed clmm leaves it out.
TEST(MixedModelCli, MixedAndRandomSlopes) {
  natlab::test::TempDir out;
  const std::string data = natlab::test::fixture("analysis/lmm-balanced.tsv");
  auto r =
      natlab::test::run_natlab("analyze " + data + " --out " + out.path.string() + " --mixed lmm");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("linear mixed model (lmer, REML): F(2, 42.00) = 66.035, p = 1.1e-13 "
                          "(Satterthwaite); SD stimulus 0.252 "
                          "participant 0.430 residual 0.894\n"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("  Gen - Orig: -1.253, t(42.0) = -11.44, p (Tukey) = 5.2e-14 ***"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("ordinal mixed model"), std::string::npos);
  EXPECT_NE(r.output.find("items.svg, items.png"), std::string::npos);
  r = natlab::test::run_natlab("analyze " + data + " --out " + out.path.string() +
                               " --mixed lmm --random-slopes");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("SD stimulus 0.252 participant 0.453 participant categoryGen 0.07"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("; singular fit\n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("note: The linear mixed model's fit is singular"), std::string::npos)
      << r.output;
  r = natlab::test::run_natlab("analyze " + data + " --out " + out.path.string() + " --mixed clmm");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("linear mixed model"), std::string::npos) << r.output;
  const auto j = nlohmann::json::parse(slurp(out.path / "results.json"));
  EXPECT_TRUE(j.at("linear_mixed_model").is_null());
}

}  // namespace
