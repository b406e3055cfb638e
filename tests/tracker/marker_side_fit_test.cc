#include <gtest/gtest.h>

#include <random>

#include "marker_side_fit.h"

namespace monotag {
namespace {

// Views of a marker at `centre` from cameras on an arc, its offsets as a pose at a side
// `declared_over_true` times its true side would place it.
std::vector<MarkerSideView> Views(const Eigen::Vector3d& centre, double declared_over_true, double noise_m,
                                  double arc_m, int count) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, noise_m);
  std::vector<MarkerSideView> views;
  for (int i = 0; i < count; ++i) {
    const double s = count > 1 ? static_cast<double>(i) / (count - 1) - 0.5 : 0.0;
    const Eigen::Vector3d camera(arc_m * s, 0.1 * arc_m * s * s, -0.5);
    const Eigen::Vector3d offset = (centre - camera) * declared_over_true;
    views.push_back({camera, offset + Eigen::Vector3d(noise(rng), noise(rng), noise(rng))});
  }
  return views;
}

TEST(MarkerSideFit, ARightSideFitsOneAndIsNotContradicted) {
  const MarkerSideFit fit = FitMarkerSide(Views({0.1, 0.2, 0.0}, 1.0, 0.001, 0.3, 20));
  EXPECT_NEAR(fit.ratio, 1.0, 0.01);
  EXPECT_LT(fit.ratio_sigma, 0.01);
  EXPECT_LT((fit.centre - Eigen::Vector3d(0.1, 0.2, 0.0)).norm(), 0.005);
  EXPECT_FALSE(SideContradicted(fit, 0.15));
}

// One of two anchors declared 0.096 m instead of 0.048 m (the case that used to bend maps).
TEST(MarkerSideFit, ADoubledSideMeasuresOneHalf) {
  const MarkerSideFit fit = FitMarkerSide(Views({0.1, 0.2, 0.0}, 2.0, 0.002, 0.3, 20));
  EXPECT_NEAR(fit.ratio, 0.5, 0.01);
  EXPECT_TRUE(SideContradicted(fit, 0.15));
}

// From one place (no baseline) the side is unobservable: no verdict either way.
TEST(MarkerSideFit, WithoutBaselineNothingIsDecided) {
  const MarkerSideFit fit = FitMarkerSide(Views({0.1, 0.2, 0.0}, 2.0, 0.0, 0.0, 10));
  EXPECT_FALSE(std::isfinite(fit.ratio_sigma));
  EXPECT_FALSE(SideContradicted(fit, 0.15));
}

// A small error hidden in large noise is not called a contradiction: five sigmas are needed.
TEST(MarkerSideFit, NoiseWithinFiveSigmasIsNotAContradiction) {
  const MarkerSideFit fit = FitMarkerSide(Views({0.1, 0.2, 0.0}, 1.2, 0.08, 0.05, 6));
  EXPECT_GT(5.0 * fit.ratio_sigma, std::abs(fit.ratio - 1.0));
  EXPECT_FALSE(SideContradicted(fit, 0.15));
}

// A wrong IPPE branch is one view far off: trimmed before the verdict.
TEST(MarkerSideFit, OneWildViewIsTrimmed) {
  std::vector<MarkerSideView> views = Views({0.1, 0.2, 0.0}, 1.0, 0.001, 0.3, 20);
  views[5].centre_offset += Eigen::Vector3d(0.2, -0.1, 0.3);
  const MarkerSideFit fit = FitMarkerSide(views);
  EXPECT_EQ(fit.views, 19);
  EXPECT_NEAR(fit.ratio, 1.0, 0.01);
}

}  // namespace
}  // namespace monotag
