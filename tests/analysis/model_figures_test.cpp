// The model's figures from plain numbers (analysis/model_figures.hpp): what they hold, that they
// are written as PNG and SVG, and the training log reader's errors.
#include "analysis/model_figures.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>

#include "core/error.hpp"
#include "test_support.hpp"

namespace natlab::analysis {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void expect_png_and_svg(const PanelFigureSpec& f, const test::TempDir& dir) {
  write_panels(f, dir / "f.png");
  write_panels(f, dir / "f.svg");
  const std::string png = slurp(dir / "f.png"), svg = slurp(dir / "f.svg");
  EXPECT_EQ(png.substr(0, 8), "\x89PNG\r\n\x1a\n");
  EXPECT_GT(png.size(), 2000u);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
}

// Three classes around different centres in 6-D, 12 points each, and 8 Gen points.
LatentPoints three_classes() {
  LatentPoints p;
  p.latent = 6;
  p.label_names = {"walk", "run", "bow", "kick"};  // kick: not in the test set
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i < 12; ++i) {
      for (int j = 0; j < 6; ++j) p.test.push_back((j == c ? 8.0 : 0.0) + std::sin(i * 7.0 + j));
      p.labels.push_back(c);
    }
  for (int i = 0; i < 8 * 6; ++i) p.gen.push_back(std::cos(i * 3.0));
  return p;
}

TEST(LatentFigure, OnePanelPerMethodWithClassesAndGen) {
  const LatentPoints p = three_classes();
  const PanelFigureSpec both = latent_figure(p, "both", {}, "t");
  ASSERT_EQ(both.panels.size(), 2u);
  for (const Panel& panel : both.panels) {
    ASSERT_EQ(panel.series.size(), 4u);  // walk, run, bow, Gen (no kick)
    EXPECT_EQ(panel.series[0].label, "walk");
    EXPECT_EQ(panel.series[2].label, "bow");
    EXPECT_EQ(panel.series[3].label, "Gen");
    EXPECT_EQ(panel.series[3].mark, PanelMark::cross);
    EXPECT_EQ(panel.series[3].x.size(), 8u);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(panel.series[c].x.size(), 12u);
  }
  // PCA: the classes lie apart along the first two components.
  const Panel& pca = both.panels[0];
  EXPECT_NE(pca.x_label.find("PC 1"), std::string::npos);
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
  };
  const double d01 = std::hypot(mean(pca.series[0].x) - mean(pca.series[1].x),
                                mean(pca.series[0].y) - mean(pca.series[1].y));
  EXPECT_GT(d01, 8.0);
  EXPECT_EQ(latent_figure(p, "pca", {}, "t").panels.size(), 1u);
  EXPECT_THROW(latent_figure(p, "umap", {}, "t"), Error);
  test::TempDir dir;
  expect_png_and_svg(both, dir);
}

TEST(TrajectoryFigure, ARowOfThreeAxesPerJoint) {
  JointTrack a{"LeftHand", {}, {}}, b{"RightFoot", {}, {}};
  for (int f = 0; f < 120; ++f)
    for (int c = 0; c < 3; ++c) {
      a.original.push_back(std::sin(f * 0.1 + c)),
          a.reconstruction.push_back(std::sin(f * 0.1 + c) + 0.02);
      b.original.push_back(0.1 * c), b.reconstruction.push_back(0.1 * c + 0.01);
    }
  const PanelFigureSpec f = trajectory_figure({a, b}, 60, "body-local", "clip");
  ASSERT_EQ(f.panels.size(), 6u);
  EXPECT_EQ(f.columns, 3);
  EXPECT_EQ(f.panels[4].title, "RightFoot y");
  ASSERT_EQ(f.panels[0].series.size(), 2u);
  EXPECT_DOUBLE_EQ(f.panels[0].series[0].x.back(), 119.0 / 60);  // seconds
  EXPECT_DOUBLE_EQ(f.panels[1].series[1].y[0], a.reconstruction[1]);
  test::TempDir dir;
  expect_png_and_svg(f, dir);
  b.reconstruction.pop_back();
  EXPECT_THROW(trajectory_figure({b}, 60, "body-local", ""), Error);
}

constexpr const char* kHeader =
    "epoch,alpha,train_loss,train_recon,train_kl,test_recon_mse,test_recon_mm,test_kl,seconds,"
    "best\n";

std::string write_log(const test::TempDir& dir, const std::string& text) {
  const std::string path = dir / "m.log.csv";
  std::ofstream(path) << text;
  return path;
}

TEST(TrainingLog, ReadsEveryColumnAndDrawsFourPanels) {
  test::TempDir dir;
  const std::string path = write_log(dir, std::string(kHeader) +
                                              "1,0.1,2000,1500,38815331,0.6,76.0,1219,132,1\n"
                                              "2,0.2,900,800,500,0.3,48.5,782,89,1\r\n"
                                              "3,0.3,700,650,400,0.31,49.0,700,90,0\n");
  const auto log = read_training_log(path);
  ASSERT_EQ(log.size(), 3u);
  EXPECT_EQ(log[1].epoch, 2);
  EXPECT_DOUBLE_EQ(log[0].train_kl, 38815331);
  EXPECT_DOUBLE_EQ(log[1].test_recon_mm, 48.5);
  EXPECT_TRUE(log[1].best);
  EXPECT_FALSE(log[2].best);
  const PanelFigureSpec f = training_figure(log, "m");
  ASSERT_EQ(f.panels.size(), 4u);
  EXPECT_TRUE(f.panels[1].log_y);       // KL spans orders of magnitude
  EXPECT_FALSE(f.panels[0].log_y);      // the loss less than one
  EXPECT_EQ(f.panels[3].guide_x, 2.0);  // the last epoch marked best
  EXPECT_EQ(f.panels[3].series[0].y, (std::vector<double>{76.0, 48.5, 49.0}));
  expect_png_and_svg(f, dir);
}

TEST(TrainingLog, MalformedLogsNameFileAndLine) {
  test::TempDir dir;
  auto error_of = [&](const std::string& text) {
    const std::string path = write_log(dir, text);
    try {
      read_training_log(path);
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(path + ":", 0), 0u) << m;
      return m.substr(path.size());
    }
    ADD_FAILURE() << "no error for:\n" << text;
    return std::string();
  };
  const std::string row = "1,0.1,2000,1500,300,0.6,76.0,1219,132,1\n";
  EXPECT_EQ(error_of(std::string(kHeader) + row + "2,0.2,abc,800,500,0.3,48,782,89,1\n"),
            ":3: train_loss: 'abc' is not a number");
  EXPECT_EQ(error_of(std::string(kHeader) + row + "2,0.2,900\n"),
            ":3: 3 fields, the header has 10");
  EXPECT_EQ(error_of(std::string(kHeader) + "0,0.1,2000,1500,300,0.6,76.0,1219,132,1\n")
                .rfind(":2: epoch: '0' is not an epoch number", 0),
            0u);
  EXPECT_EQ(error_of(std::string(kHeader) + "1,0.1,2000,1500,300,0.6,76.0,1219,132,2\n"),
            ":2: best: must be 0 or 1");
  EXPECT_EQ(error_of("epoch,alpha\n1,0\n").rfind(":1: no column 'train_loss'", 0), 0u);
  EXPECT_EQ(error_of(""), ":1: empty file, expected a header line");
  EXPECT_EQ(error_of(kHeader), ":1: no epochs after the header");
  EXPECT_THROW(read_training_log(dir / "missing.csv"), Error);
}

}  // namespace
}  // namespace natlab::analysis
