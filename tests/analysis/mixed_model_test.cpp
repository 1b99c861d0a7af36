// The linear mixed model (analysis/mixed_model.hpp) against R 4.2.2 with lme4 1.1-31, lmerTest
// 3.1-3 and emmeans 1.8.4-1 (Debian's r-cran-* packages). The expected values were printed by
// tests/data/analysis/make_lmm_datasets.R (the R commands are pasted beside each block, the script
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
#include "test_support.hpp"

namespace {

using namespace natlab::analysis;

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

LmmReference balanced() {
  // tests/data/analysis/lmm-balanced.tsv, read as in make_lmm_datasets.R:
  //   d <- read.delim("lmm-balanced.tsv", na.strings = "n/a"); d <- d[!is.na(d$rating), ]; d$category <- factor(d$category)
  //   m <- lmerTest::lmer(rating ~ category + (1 | participant) + (1 | stimulus), data = d)
  LmmReference r;
  r.file = "lmm-balanced.tsv";
  r.slopes = false;
  r.tight = false;
  // getME(m, "theta"); REMLcrit(m); sigma(m); isSingular(m)
  r.theta = {0.28162877563433608, 0.48133006619164204};
  r.reml = 3621.4905629231707;
  r.sigma = 0.89399695693789316;
  r.singular = false;
  // as.data.frame(VarCorr(m)): grp, var1, var2, vcov, sdcor
  r.vc.push_back({"stimulus", "(Intercept)", "", 0.063390785779524103, 0.251775268403241104});
  r.vc.push_back({"participant", "(Intercept)", "", 0.18516464306057148, 0.43030761445804266});
  r.vc.push_back({"Residual", "", "", 0.79923055901421325, 0.89399695693789316});
  // coef(summary(m)): Estimate, Std. Error, df, t value, Pr(>|t|)
  r.fixed.push_back({"(Intercept)",
                     {2.9088888888886983e+00, 1.5658411349902998e-01, 1.4510408374930099e+01,
                      1.8577164846973563e+01, 1.6088233478914359e-11}});
  r.fixed.push_back({"categoryGen",
                     {-7.3111111111112903e-01, 1.0956386534092419e-01, 4.1999964906141493e+01,
                      -6.6729218509785921e+00, 4.2763588433819894e-08}});
  r.fixed.push_back({"categoryOrig",
                     {5.2222222222220205e-01, 1.0956386534092419e-01, 4.1999964906486433e+01,
                      4.7663727506986930e+00, 2.2647334796603627e-05}});
  // anova(m) (lmerTest, type III, Satterthwaite): Sum Sq, Mean Sq, NumDF, DenDF, F value, Pr(>F)
  r.anova = {1.0555366393129592e+02, 5.2776831965647958e+01, 2.0000000000000000e+00,
             4.1999964899327090e+01, 6.6034552070611440e+01, 1.0791568557741787e-13};
  // emmeans(m, pairwise ~ category, lmer.df = "satterthwaite"): $emmeans emmean, SE, df; $contrasts
  //   estimate, SE, df, t.ratio, p.value (Tukey: ptukey(sqrt(2) * abs(t), k, df, lower.tail = FALSE))
  r.emm.push_back({"Bln", {2.90888888888869834, 0.15658411349902998, 14.51040837493009938}});
  r.emm.push_back({"Gen", {2.17777777777756931, 0.15658411349903317, 14.51040836680657264}});
  r.emm.push_back({"Orig", {3.43111111111090050, 0.15658411349903317, 14.51040836680586565}});
  r.contrasts.push_back({"Bln - Gen",
                         {7.3111111111112903e-01, 1.0956386534092419e-01, 4.1999964906141493e+01,
                          6.6729218509785921e+00, 1.2723104947376385e-07}});
  r.contrasts.push_back({"Bln - Orig",
                         {-5.2222222222220205e-01, 1.0956386534092419e-01, 4.1999964906486433e+01,
                          -4.7663727506986930e+00, 6.6251008372986142e-05}});
  r.contrasts.push_back({"Gen - Orig",
                         {-1.2533333333333312e+00, 1.0956386534092401e-01, 4.1999964885353002e+01,
                          -1.1439294601677306e+01, 1.1214362771738706e-12}});
  return r;
}

LmmReference balanced_slopes() {
  // tests/data/analysis/lmm-balanced.tsv, read as in make_lmm_datasets.R:
  //   d <- read.delim("lmm-balanced.tsv", na.strings = "n/a"); d <- d[!is.na(d$rating), ]; d$category <- factor(d$category)
  //   m <- lmerTest::lmer(rating ~ category + (1 + category | participant) + (1 | stimulus), data = d)
  LmmReference r;
  r.file = "lmm-balanced.tsv";
  r.slopes = true;
  r.tight = false;
  // getME(m, "theta"); REMLcrit(m); sigma(m); isSingular(m)
  r.theta = {2.8189621071678922e-01, 5.0695603303928372e-01, -7.9060516933809402e-02,
             3.1073028127199484e-03, 0.0000000000000000e+00, 3.6272307225839894e-06,
             1.1198375067039037e-05};
  r.reml = 3619.7881831963296;
  r.sigma = 0.89339190854239225;
  r.singular = true;
  // as.data.frame(VarCorr(m)): grp, var1, var2, vcov, sdcor
  r.vc.push_back({"stimulus", "(Intercept)", "", 0.063425296426790095, 0.251843793703140695});
  r.vc.push_back({"participant", "(Intercept)", "", 0.20512784664601735, 0.45291041790404574});
  r.vc.push_back({"participant", "categoryGen", "", 0.0049888831129467548, 0.0706320261138441013});
  r.vc.push_back(
      {"participant", "categoryOrig", "", 7.7065041778071208e-06, 2.7760591092062721e-03});
  r.vc.push_back(
      {"participant", "(Intercept)", "categoryGen", -0.031989980464630606, -1.000000000000000000});
  r.vc.push_back(
      {"participant", "(Intercept)", "categoryOrig", 0.0012572970697854674, 0.9999928247452701813});
  r.vc.push_back({"participant", "categoryGen", "categoryOrig", -0.00019607727258055975,
                  -0.99999282474527018127});
  r.vc.push_back({"Residual", "", "", 0.79814910224901814, 0.89339190854239225});
  // coef(summary(m)): Estimate, Std. Error, df, t value, Pr(>|t|)
  r.fixed.push_back({"(Intercept)",
                     {2.9088888888887467e+00, 1.6283366492031451e-01, 1.2589978385612010e+01,
                      1.7864173789322141e+01, 2.5525431112053488e-10}});
  r.fixed.push_back({"categoryGen",
                     {-7.3111111111110316e-01, 1.1181647394217969e-01, 4.0469217428306436e+01,
                      -6.5384919174714877e+00, 7.8612087215943441e-08}});
  r.fixed.push_back({"categoryOrig",
                     {5.2222222222219594e-01, 1.0956644643313700e-01, 4.1998724141724480e+01,
                      4.7662604677142877e+00, 2.2656768160080589e-05}});
  // anova(m) (lmerTest, type III, Satterthwaite): Sum Sq, Mean Sq, NumDF, DenDF, F value, Pr(>F)
  r.anova = {1.0051265065592776e+02, 5.0256325327963879e+01, 2.0000000000000000e+00,
             4.0888187797160292e+01, 6.2966086394574660e+01, 3.2793643559421230e-13};
  // emmeans(m, pairwise ~ category, lmer.df = "satterthwaite"): $emmeans emmean, SE, df; $contrasts
  //   estimate, SE, df, t.ratio, p.value (Tukey: ptukey(sqrt(2) * abs(t), k, df, lower.tail = FALSE))
  r.emm.push_back({"Bln", {2.90888888888874675, 0.16283366492031451, 12.58997838561201021}});
  r.emm.push_back({"Gen", {2.1777777777776435, 0.1435816654373098, 13.9355245735096585}});
  r.emm.push_back({"Orig", {3.43111111111094269, 0.16360633391087395, 12.55048137621461102}});
  r.contrasts.push_back({"Bln - Gen",
                         {7.3111111111110316e-01, 1.1181647394217969e-01, 4.0469217428306436e+01,
                          6.5384919174714877e+00, 2.3359043788140355e-07}});
  r.contrasts.push_back({"Bln - Orig",
                         {-5.2222222222219594e-01, 1.0956644643313700e-01, 4.1998724141724480e+01,
                          -4.7662604677142877e+00, 6.6278421721799319e-05}});
  r.contrasts.push_back({"Gen - Orig",
                         {-1.2533333333332992e+00, 1.1199513359872408e-01, 4.0349052493570802e+01,
                          -1.1190962437921302e+01, 7.8148598703364769e-13}});
  return r;
}

LmmReference unbalanced() {
  // tests/data/analysis/lmm-unbalanced.tsv, read as in make_lmm_datasets.R:
  //   d <- read.delim("lmm-unbalanced.tsv", na.strings = "n/a"); d <- d[!is.na(d$rating), ]; d$category <- factor(d$category)
  //   m <- lmerTest::lmer(rating ~ category + (1 | participant) + (1 | stimulus), data = d)
  LmmReference r;
  r.file = "lmm-unbalanced.tsv";
  r.slopes = false;
  r.tight = false;
  // getME(m, "theta"); REMLcrit(m); sigma(m); isSingular(m)
  r.theta = {0.34564623588227572, 0.45143385078176784};
  r.reml = 2367.6991853868494;
  r.sigma = 0.88621102659465056;
  r.singular = false;
  // as.data.frame(VarCorr(m)): grp, var1, var2, vcov, sdcor
  r.vc.push_back({"stimulus", "(Intercept)", "", 0.093829188934108326, 0.306315505539808297});
  r.vc.push_back({"participant", "(Intercept)", "", 0.16005252938346451, 0.40006565634088675});
  r.vc.push_back({"Residual", "", "", 0.78536998365794441, 0.88621102659465056});
  // coef(summary(m)): Estimate, Std. Error, df, t value, Pr(>|t|)
  r.fixed.push_back({"(Intercept)",
                     {2.8952877479524703e+00, 1.4789700933219591e-01, 3.1821598275420889e+01,
                      1.9576377920186864e+01, 2.6107405293478024e-19}});
  r.fixed.push_back({"categoryGen",
                     {-0.57259706295542378562, 0.15261040640306622329, 33.44213736948516668690,
                      -3.75201846617924505978, 0.00066664785252695152}});
  r.fixed.push_back({"categoryOrig",
                     {0.17142430472787920, 0.13947712765042000, 32.72591008592425510,
                      1.22904957691364536, 0.22781763942186317}});
  // anova(m) (lmerTest, type III, Satterthwaite): Sum Sq, Mean Sq, NumDF, DenDF, F value, Pr(>F)
  r.anova = {2.0792317328966121e+01, 1.0396158664483060e+01, 2.0000000000000000e+00,
             3.3264854185005987e+01, 1.3237275272556055e+01, 5.8990919413808985e-05};
  // emmeans(m, pairwise ~ category, lmer.df = "satterthwaite"): $emmeans emmean, SE, df; $contrasts
  //   estimate, SE, df, t.ratio, p.value (Tukey: ptukey(sqrt(2) * abs(t), k, df, lower.tail = FALSE))
  r.emm.push_back({"Bln", {2.89528774795247035, 0.14789700933219591, 31.82159827542088948}});
  r.emm.push_back({"Gen", {2.32269068499704634, 0.15582790525911386, 35.68068789021138798}});
  r.emm.push_back({"Orig", {3.06671205268034974, 0.14297372440350958, 29.53197036197074254}});
  r.contrasts.push_back({"Bln - Gen",
                         {0.572597062955423786, 0.152610406403066223, 33.442137369485166687,
                          3.752018466179245060, 0.001880529911339246}});
  r.contrasts.push_back({"Bln - Orig",
                         {-0.17142430472787920, 0.13947712765042000, 32.72591008592425510,
                          -1.22904957691364536, 0.44494151134379056}});
  r.contrasts.push_back({"Gen - Orig",
                         {-7.4402136768330296e-01, 1.4788849870056955e-01, 3.3713463921043825e+01,
                          -5.0309616651780749e+00, 4.6635240360304309e-05}});
  return r;
}

LmmReference singular() {
  // tests/data/analysis/lmm-singular.tsv, read as in make_lmm_datasets.R:
  //   d <- read.delim("lmm-singular.tsv", na.strings = "n/a"); d <- d[!is.na(d$rating), ]; d$category <- factor(d$category)
  //   m <- lmerTest::lmer(rating ~ category + (1 | participant) + (1 | stimulus), data = d)
  LmmReference r;
  r.file = "lmm-singular.tsv";
  r.slopes = false;
  r.tight = false;
  // getME(m, "theta"); REMLcrit(m); sigma(m); isSingular(m)
  r.theta = {0.39606617613209255, 0.00000000000000000};
  r.reml = 1352.9046522367248;
  r.sigma = 0.9490492316396073;
  r.singular = true;
  // as.data.frame(VarCorr(m)): grp, var1, var2, vcov, sdcor
  r.vc.push_back({"stimulus", "(Intercept)", "", 0.14129051063038198, 0.37588630013659979});
  r.vc.push_back({"participant", "(Intercept)", "", 0, 0});
  r.vc.push_back({"Residual", "", "", 0.90069444407572896, 0.94904923163960730});
  // coef(summary(m)): Estimate, Std. Error, df, t value, Pr(>|t|)
  r.fixed.push_back({"(Intercept)",
                     {3.2937500000000051e+00, 1.4056454509765789e-01, 2.6999999765054465e+01,
                      2.3432295801986598e+01, 1.7737713959077365e-19}});
  r.fixed.push_back({"categoryGen",
                     {-0.6062500000000041744, 0.1987882860659123396, 26.9999997603428170123,
                      -3.0497269834047946446, 0.0050844856720191779}});
  r.fixed.push_back({"categoryOrig",
                     {-0.21875000000000475, 0.19878828606591234, 26.99999976085168640,
                      -1.10041695277494211, 0.28086497399162974}});
  // anova(m) (lmerTest, type III, Satterthwaite): Sum Sq, Mean Sq, NumDF, DenDF, F value, Pr(>F)
  r.anova = {8.593562762774853425,  4.296781381387426713, 2.000000000000000000,
             26.999999759133121557, 4.770520579591984500, 0.016821643788358862};
  // emmeans(m, pairwise ~ category, lmer.df = "satterthwaite"): $emmeans emmean, SE, df; $contrasts
  //   estimate, SE, df, t.ratio, p.value (Tukey: ptukey(sqrt(2) * abs(t), k, df, lower.tail = FALSE))
  r.emm.push_back({"Bln", {3.29375000000000506, 0.14056454509765789, 26.99999976505446497}});
  r.emm.push_back({"Gen", {2.68750000000000089, 0.14056454509765787, 26.99999975575683564}});
  r.emm.push_back({"Orig", {3.07500000000000018, 0.14056454509765787, 26.99999975664890783}});
  r.contrasts.push_back({"Bln - Gen",
                         {0.606250000000004174, 0.198788286065912340, 26.999999760342817012,
                          3.049726983404794645, 0.013636618739918283}});
  r.contrasts.push_back({"Bln - Orig",
                         {0.21875000000000475, 0.19878828606591234, 26.99999976085168640,
                          1.10041695277494211, 0.52204997097010075}});
  r.contrasts.push_back({"Gen - Orig",
                         {-0.38749999999999940, 0.19878828606591231, 26.99999975620485415,
                          -1.94931003062985253, 0.14448820300670340}});
  return r;
}

LmmReference slopes() {
  // tests/data/analysis/lmm-slopes.tsv, read as in make_lmm_datasets.R:
  //   d <- read.delim("lmm-slopes.tsv", na.strings = "n/a"); d <- d[!is.na(d$rating), ]; d$category <- factor(d$category)
  //   m <- lmerTest::lmer(rating ~ category + (1 + category | participant) + (1 | stimulus), data = d)
  LmmReference r;
  r.file = "lmm-slopes.tsv";
  r.slopes = true;
  r.tight = false;
  // getME(m, "theta"); REMLcrit(m); sigma(m); isSingular(m)
  r.theta = {0.31739231396336265, 0.86655188045258058, -0.36381724904741108, -0.46868405205350983,
             0.52343872683849024, 0.10394369598104161, 0.57371096697095114};
  r.reml = 3087.3795915834976;
  r.sigma = 0.85986360954363705;
  r.singular = false;
  // as.data.frame(VarCorr(m)): grp, var1, var2, vcov, sdcor
  r.vc.push_back({"stimulus", "(Intercept)", "", 0.074482106375050872, 0.272914100725944297});
  r.vc.push_back({"participant", "(Intercept)", "", 0.55519849095177409, 0.74511642778278220});
  r.vc.push_back({"participant", "categoryGen", "", 0.30044194825537224, 0.54812585074540343});
  r.vc.push_back({"participant", "categoryOrig", "", 0.41375873110780265, 0.64324080336045431});
  r.vc.push_back(
      {"participant", "(Intercept)", "categoryGen", -0.23309716614757464, -0.57073245597651956});
  r.vc.push_back(
      {"participant", "(Intercept)", "categoryOrig", -0.30028516965120211, -0.62652176079140354});
  r.vc.push_back(
      {"participant", "categoryGen", "categoryOrig", 0.16630065842428216, 0.47167200259712178});
  r.vc.push_back({"Residual", "", "", 0.73936542701741237, 0.85986360954363705});
  // coef(summary(m)): Estimate, Std. Error, df, t value, Pr(>|t|)
  r.fixed.push_back({"(Intercept)",
                     {3.5859374999999298e+00, 2.0695936480848098e-01, 2.0063608288699371e+01,
                      1.7326770901709793e+01, 1.5437864140117008e-13}});
  r.fixed.push_back({"categoryGen",
                     {-9.5833333333330029e-01, 1.8719553349599821e-01, 2.9120228460160295e+01,
                      -5.1194241413553128e+00, 1.7999670382414387e-05}});
  r.fixed.push_back({"categoryOrig",
                     {-0.013020833333259488, 0.205242458300246206, 26.534224232715207137,
                      -0.063441226737849243, 0.949890673895790405}});
  // anova(m) (lmerTest, type III, Satterthwaite): Sum Sq, Mean Sq, NumDF, DenDF, F value, Pr(>F)
  r.anova = {2.4950223889157904e+01, 1.2475111944578952e+01, 2.0000000000000000e+00,
             2.7614087034921578e+01, 1.6872728273085940e+01, 1.6307519273268910e-05};
  // emmeans(m, pairwise ~ category, lmer.df = "satterthwaite"): $emmeans emmean, SE, df; $contrasts
  //   estimate, SE, df, t.ratio, p.value (Tukey: ptukey(sqrt(2) * abs(t), k, df, lower.tail = FALSE))
  r.emm.push_back({"Bln", {3.58593749999992983, 0.20695936480848098, 20.06360828869937052}});
  r.emm.push_back({"Gen", {2.62760416666662966, 0.18020170553977793, 21.96789149338573566}});
  r.emm.push_back({"Orig", {3.57291666666667052, 0.17651190659490579, 22.31143911557322213}});
  r.contrasts.push_back({"Bln - Gen",
                         {9.5833333333330029e-01, 1.8719553349599821e-01, 2.9120228460160295e+01,
                          5.1194241413553128e+00, 5.2275895234599190e-05}});
  r.contrasts.push_back({"Bln - Orig",
                         {0.013020833333259488, 0.205242458300246206, 26.534224232715207137,
                          0.063441226737849243, 0.997783682889471502}});
  r.contrasts.push_back({"Gen - Orig",
                         {-0.94531250000004074519, 0.20028606080317754023, 27.18901736943115210465,
                          -4.71981173432236822407, 0.00018304034878380282}});
  return r;
}

LmmReference slopes_tight() {
  // tests/data/analysis/lmm-slopes.tsv, read as in make_lmm_datasets.R:
  //   d <- read.delim("lmm-slopes.tsv", na.strings = "n/a"); d <- d[!is.na(d$rating), ]; d$category <- factor(d$category)
  //   m <- lmerTest::lmer(rating ~ category + (1 + category | participant) + (1 | stimulus), data = d, control = tight)
  //   tight <- lmerControl(optCtrl = list(xtol_rel = 1e-13, xtol_abs = 1e-13, ftol_abs = 1e-14))
  LmmReference r;
  r.file = "lmm-slopes.tsv";
  r.slopes = true;
  r.tight = true;
  // getME(m, "theta"); REMLcrit(m); sigma(m); isSingular(m)
  r.theta = {0.31740291136612525, 0.86653894540203535, -0.36379945434262706, -0.46870115563288417,
             0.52342740788808273, 0.10394792637313244, 0.57372692502028599};
  r.reml = 3087.3795914769116;
  r.sigma = 0.85986307019297736;
  r.singular = false;
  // as.data.frame(VarCorr(m)): grp, var1, var2, vcov, sdcor
  r.vc.push_back({"stimulus", "(Intercept)", "", 0.074486986775640418, 0.272923041855465953});
  r.vc.push_back({"participant", "(Intercept)", "", 0.55518121966343015, 0.74510483803517891});
  r.vc.push_back({"participant", "categoryGen", "", 0.30042323721760389, 0.54810878228468840});
  r.vc.push_back({"participant", "categoryOrig", "", 0.41378425466439511, 0.64326064286912121});
  r.vc.push_back(
      {"participant", "(Intercept)", "categoryGen", -0.23308199342514591, -0.57072195494051270});
  r.vc.push_back(
      {"participant", "(Intercept)", "categoryOrig", -0.30029126864136052, -0.62652490736556243});
  r.vc.push_back(
      {"participant", "categoryGen", "categoryOrig", 0.16629965124769075, 0.47166928634335209});
  r.vc.push_back({"Residual", "", "", 0.73936449948169314, 0.85986307019297736});
  // coef(summary(m)): Estimate, Std. Error, df, t value, Pr(>|t|)
  r.fixed.push_back({"(Intercept)",
                     {3.5859374999998956e+00, 2.0695773363418510e-01, 2.0064919559380655e+01,
                      1.7326907465745332e+01, 1.5416570954390841e-13}});
  r.fixed.push_back({"categoryGen",
                     {-9.5833333333329840e-01, 1.8719456960652836e-01, 2.9122761277719974e+01,
                      -5.1194505019438168e+00, 1.7994156183526457e-05}});
  r.fixed.push_back({"categoryOrig",
                     {-0.013020833333279977, 0.205248314196727011, 26.532849041943087798,
                      -0.063439416709653126, 0.949892126082763300}});
  // anova(m) (lmerTest, type III, Satterthwaite): Sum Sq, Mean Sq, NumDF, DenDF, F value, Pr(>F)
  r.anova = {2.4950385985109079e+01, 1.2475192992554540e+01, 2.0000000000000000e+00,
             2.7614474817599447e+01, 1.6872859058420925e+01, 1.6305773926553059e-05};
  // emmeans(m, pairwise ~ category, lmer.df = "satterthwaite"): $emmeans emmean, SE, df; $contrasts
  //   estimate, SE, df, t.ratio, p.value (Tukey: ptukey(sqrt(2) * abs(t), k, df, lower.tail = FALSE))
  r.emm.push_back({"Bln", {3.5859374999998956, 0.2069577336341851, 20.0649195593806553}});
  r.emm.push_back({"Gen", {2.62760416666659724, 0.18020184976563697, 21.96857180165563506}});
  r.emm.push_back({"Orig", {3.57291666666661545, 0.17651235324292611, 22.31278191179134751}});
  r.contrasts.push_back({"Bln - Gen",
                         {9.5833333333329840e-01, 1.8719456960652836e-01, 2.9122761277719974e+01,
                          5.1194505019438168e+00, 5.2260100806944543e-05}});
  r.contrasts.push_back({"Bln - Orig",
                         {0.013020833333279977, 0.205248314196727011, 26.532849041943087798,
                          0.063439416709653126, 0.997783809211926220}});
  r.contrasts.push_back({"Gen - Orig",
                         {-0.94531250000001842970, 0.20028945653912408331, 27.18907567493657850832,
                          -4.71973171396250368304, 0.00018307868226818957}});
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

class MixedModelAgainstR : public ::testing::TestWithParam<LmmReference (*)()> {};

TEST_P(MixedModelAgainstR, EveryNumberMatches) {
  const LmmReference ref = GetParam()();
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

std::string data_set_name(const ::testing::TestParamInfo<LmmReference (*)()>& info) {
  static const char* const names[] = {"Balanced", "Unbalanced", "Singular", "Slopes",
                                      "SlopesTight"};
  return names[info.index];
}
INSTANTIATE_TEST_SUITE_P(DataSets, MixedModelAgainstR,
                         ::testing::Values(&balanced, &unbalanced, &singular, &slopes,
                                           &slopes_tight),
                         data_set_name);

// The balanced data with random slopes: a singular fit (a correlation at -1, a slope SD near 0)
// whose optimum is flat along the singular directions, so theta and the tiny SDs are not
// determined; the REML criterion, the fixed effects and the singular verdict are.
TEST(MixedModelAgainstR, BalancedSlopesIsSingular) {
  const LmmReference ref = balanced_slopes();
  const LinearMixedModel m = fit(ref);
  EXPECT_TRUE(m.singular);
  EXPECT_FALSE(m.singular_terms.empty());
  EXPECT_NEAR(m.reml, ref.reml, 1e-8 * ref.reml);
  for (std::size_t i = 0; i < ref.fixed.size(); ++i)
    EXPECT_NEAR(m.fixed[i].estimate, ref.fixed[i].second[0], 1e-8);
  EXPECT_NEAR(m.anova.f, ref.anova[4], 1e-3 * ref.anova[4]);
}

TEST(MixedModelAgainstR, SingularNamesTheTerm) {
  const LinearMixedModel m = fit(singular());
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
  EXPECT_NEAR(m.at("reml_criterion").get<double>(), 3621.4905629231707, 1e-6);
  EXPECT_NEAR(m.at("anova").at("den_df").get<double>(), 41.999964899327090, 1e-4);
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
