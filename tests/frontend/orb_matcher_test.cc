// Matching on rendered frames whose geometry is known exactly: depth from the renderer's
// ray probe gives every keypoint's true 3-D position.
#include <gtest/gtest.h>

#include "monotag/frontend/orb_matcher.h"
#include "monotag/synth/renderer.h"
#include "monotag/synth/scenarios.h"

namespace monotag {
namespace {

struct TwoFrames {
  synth::Scene scene = synth::MakeScenario("no_markers", 1);
  std::unique_ptr<synth::Renderer> renderer;
  OrbFeatures a, b;
  Rigid3d world_from_a, world_from_b;
  TwoFrames(int frame_a, int frame_b) {
    renderer = std::make_unique<synth::Renderer>(scene, 2);
    const OrbExtractor extractor;
    a = extractor.Extract(renderer->Render(frame_a), nullptr, &renderer->camera());
    b = extractor.Extract(renderer->Render(frame_b), nullptr, &renderer->camera());
    world_from_a = renderer->Truth(frame_a).world_from_camera;
    world_from_b = renderer->Truth(frame_b).world_from_camera;
    frame_a_ = frame_a;
  }
  // Where keypoint i of frame A truly appears in frame B (nullopt when occluded/invisible).
  std::optional<Eigen::Vector2d> TrueInB(int i) const {
    const synth::ProbeHit hit = renderer->Probe(frame_a_, a.keypoints[i].pixel);
    if (hit.primitive < 0) return std::nullopt;
    // depth_m is the distance along the probe's unit ray, which is this bearing.
    const Eigen::Vector3d world = world_from_a * (a.bearings[i] * hit.depth_m);
    return renderer->camera().Project(world_from_b.Inverse() * world);
  }
  int frame_a_;
};

TEST(OrbMatcher, SearchByProjectionFindsTheTrueKeypoints) {
  const TwoFrames f(30, 36);
  std::vector<ProjectedPoint> points;
  std::vector<int> source;
  for (int i = 0; i < static_cast<int>(f.a.keypoints.size()); ++i) {
    const auto in_b = f.TrueInB(i);
    if (!in_b || !f.renderer->camera().IsInImage(*in_b)) continue;
    // A prediction off by a few pixels, as a constant-velocity model gives.
    points.push_back({*in_b + Eigen::Vector2d(2.0, -1.5), f.a.keypoints[i].octave, f.a.descriptors[i]});
    source.push_back(i);
  }
  const auto matches = MatchByProjection(f.b.keypoints, f.b.descriptors, points);
  int correct = 0;
  for (const auto& m : matches) {
    const Eigen::Vector2d truth = points[m.first].pixel - Eigen::Vector2d(2.0, -1.5);
    correct += (f.b.keypoints[m.second].pixel - truth).norm() < 2.0 * f.b.keypoints[m.second].scale;
  }
  std::printf("projection: %zu points, %zu matches, %d correct\n", points.size(), matches.size(), correct);
  EXPECT_GE(matches.size(), 0.4 * points.size());
  EXPECT_GE(correct, 0.95 * matches.size());
}

// Keypoints in the extractor's level order let each window scan only its accepted octaves;
// a keypoint out of that order sends the matcher to the full scan of every cell. Both must
// give the same matches (the extra keypoint lies far from every window).
TEST(OrbMatcher, ProjectionMatchesDoNotDependOnTheOctaveShortcut) {
  const TwoFrames f(30, 36);
  std::vector<ProjectedPoint> points;
  for (int i = 0; i < static_cast<int>(f.a.keypoints.size()); ++i) {
    const auto in_b = f.TrueInB(i);
    if (in_b && f.renderer->camera().IsInImage(*in_b))
      points.push_back({*in_b + Eigen::Vector2d(2.0, -1.5), f.a.keypoints[i].octave, f.a.descriptors[i]});
  }
  const auto level_ordered = MatchByProjection(f.b.keypoints, f.b.descriptors, points);
  std::vector<OrbKeypoint> keypoints = f.b.keypoints;
  std::vector<OrbDescriptor> descriptors = f.b.descriptors;
  ASSERT_GT(keypoints.back().octave, 0);
  OrbKeypoint outlier;
  outlier.pixel = Eigen::Vector2d(-500.0, -500.0);
  keypoints.push_back(outlier);  // octave 0 after the last level
  descriptors.push_back(descriptors.front());
  const auto full_scan = MatchByProjection(keypoints, descriptors, points);
  ASSERT_GT(level_ordered.size(), 100u);
  ASSERT_EQ(full_scan.size(), level_ordered.size());
  for (size_t m = 0; m < full_scan.size(); ++m) {
    EXPECT_EQ(full_scan[m].first, level_ordered[m].first);
    EXPECT_EQ(full_scan[m].second, level_ordered[m].second);
    EXPECT_EQ(full_scan[m].distance, level_ordered[m].distance);
  }
}

TEST(OrbMatcher, EpipolarMatchingBetweenPosedViews) {
  const TwoFrames f(30, 40);
  const Rigid3d b_from_a = f.world_from_b.Inverse() * f.world_from_a;
  const auto matches = MatchEpipolar(f.a.descriptors, f.a.bearings, f.b.descriptors, f.b.bearings, b_from_a);
  int correct = 0, checked = 0;
  for (const auto& m : matches) {
    const auto truth = f.TrueInB(m.first);
    if (!truth) continue;
    ++checked;
    correct += (f.b.keypoints[m.second].pixel - *truth).norm() < 2.0 * f.b.keypoints[m.second].scale;
  }
  std::printf("epipolar: %zu matches, %d of %d checked correct\n", matches.size(), correct, checked);
  EXPECT_GE(matches.size(), 300u);
  EXPECT_GE(correct, 0.9 * checked);
  // Brute force without geometry, for comparison: the epipolar gate is what makes it precise.
  const auto brute = MatchBruteForce(f.a.descriptors, f.b.descriptors);
  EXPECT_GT(brute.size(), 0u);
}

}  // namespace
}  // namespace monotag
