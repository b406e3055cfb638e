// Fusion of duplicates on a revisit, on rendered keyframes with true poses: points made
// again by a second visit are merged into the first visit's, and every merged point still
// explains all of its observations.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "monotag/frontend/orb_extractor.h"
#include "monotag/synth/renderer.h"
#include "monotag/synth/scenarios.h"
#include "slam/frame_tracker.h"
#include "slam/local_mapping.h"
#include "slam/point_fusion.h"

namespace monotag {
namespace {

struct Revisit {
  synth::Scene scene = synth::MakeScenario("no_markers", 3);
  synth::Renderer renderer{scene, 2};
  Map map{MapId(0)};

  OrbFeatures Features(int frame) const {
    return OrbExtractor().Extract(renderer.Render(frame), nullptr, &renderer.camera());
  }
  Rigid3d Pose(int frame) const { return renderer.Truth(frame).world_from_camera.Inverse(); }

  KeyFrameId AddKeyFrame(int frame, const OrbFeatures& features) {
    KeyFrame kf;
    kf.frame = FrameId(frame);
    kf.camera_from_world = Pose(frame);
    kf.keypoints = ToKeyPointObservations(features);
    return map.AddKeyFrame(kf);
  }
};

double WorstChi2(const Camera& camera, const Map& map) {
  double worst = 0.0;
  for (const auto& [id, point] : map.map_points())
    for (const auto& [k, index] : point.observations) {
      const KeyFrame& kf = map.keyframe(k);
      const auto pixel = camera.Project(kf.camera_from_world * point.position_world);
      if (!pixel) return 1e9;
      const double sigma = std::pow(1.2, kf.keypoints[index].octave);
      worst = std::max(worst, (*pixel - kf.keypoints[index].pixel).squaredNorm() / (sigma * sigma));
    }
  return worst;
}

TEST(PointFusion, ASecondVisitsPointsMergeIntoTheFirstVisits) {
  Revisit r;
  const Camera& camera = r.renderer.camera();
  // First visit: two keyframes and their points.
  const KeyFrameId a = r.AddKeyFrame(20, r.Features(20));
  const KeyFrameId b = r.AddKeyFrame(32, r.Features(32));
  ASSERT_GE(TriangulateNewPoints(camera, &r.map, b, {a}), 200);
  // Second visit from nearly the same places: the first keyframe re-observes only a few of
  // the old points (as tracking on a revisit often does), then triangulation makes the
  // rest again.
  const OrbFeatures features_c = r.Features(21);
  std::vector<MapPointId> old_points;
  for (const auto& [id, point] : r.map.map_points()) old_points.push_back(id);
  const FrameTrackingResult tracked = TrackFrame(camera, r.map, old_points, features_c, r.Pose(21));
  ASSERT_TRUE(tracked.ok);
  const KeyFrameId c = r.AddKeyFrame(21, features_c);
  for (size_t i = 0; i < tracked.inlier_matches.size() && i < 30; ++i)
    r.map.AddObservation(c, tracked.inlier_matches[i].first, tracked.inlier_matches[i].second);
  r.map.UpdateConnections(c);
  const KeyFrameId d = r.AddKeyFrame(33, r.Features(33));
  const int remade = TriangulateNewPoints(camera, &r.map, d, {c});
  ASSERT_GE(remade, 150);
  r.map.UpdateConnections(d);

  const size_t before = r.map.map_points().size();
  const double worst_before = WorstChi2(camera, r.map);
  const PointFusionResult fused = FuseNewPoints(camera, &r.map, d);
  std::printf("first visit %zu points, remade %d, merged %d, observations added %d, %d keyframes searched\n",
              old_points.size(), remade, fused.merged, fused.observations, fused.targets);
  EXPECT_GE(fused.targets, 2);  // c, and through it the first visit
  EXPECT_GE(fused.merged, remade / 3);
  EXPECT_EQ(r.map.map_points().size(), before - fused.merged);
  ASSERT_TRUE(r.map.keyframe(d).covisibility.count(b));
  EXPECT_GE(r.map.keyframe(d).covisibility.at(b), fused.merged / 2);
  // No wrong merge: from the true poses every point explains each of its observations as
  // well as before (tracking's inliers were accepted at its own refined pose).
  EXPECT_LE(WorstChi2(camera, r.map), std::max(5.991, worst_before) + 1e-6);
}

}  // namespace
}  // namespace monotag
