// Merging two maps of one rendered scene: a metric map and an arbitrary-scale map of a later
// stretch, built in a world moved by a known similarity. The place match must be verified,
// the arbitrary map must join the metric one (never the reverse) at the true poses, and the
// shared points must be fused so that the two parts become covisible.
#include <gtest/gtest.h>

#include "monotag/frontend/orb_extractor.h"
#include "monotag/synth/renderer.h"
#include "monotag/synth/scenarios.h"
#include "monotag/tracker/frame_tracker.h"
#include "monotag/tracker/local_mapping.h"
#include "monotag/tracker/loop_closing.h"
#include "monotag/tracker/map_merging.h"

namespace monotag {
namespace {

struct Scene {
  synth::Scene scene = synth::MakeScenario("no_markers", 3);
  std::unique_ptr<synth::Renderer> renderer = std::make_unique<synth::Renderer>(scene, 2);

  // Two keyframes at true poses with the points triangulated between them.
  std::pair<KeyFrameId, KeyFrameId> AddPair(Map* map, int first, int second) {
    auto add = [&](int frame) {
      const OrbFeatures features = OrbExtractor().Extract(renderer->Render(frame), nullptr, &renderer->camera());
      KeyFrame kf;
      kf.frame = FrameId(frame);
      kf.camera_from_world = renderer->Truth(frame).world_from_camera.Inverse();
      kf.keypoints = ToKeyPointObservations(features);
      const KeyFrameId id = map->AddKeyFrame(kf);
      map->SetFrameAnchor(FrameId(frame), {id, Rigid3d()});
      return id;
    };
    const KeyFrameId a = add(first), b = add(second);
    TriangulateNewPoints(renderer->camera(), map, b, {a});
    return {a, b};
  }
};

TEST(MapMerging, AnArbitraryMapJoinsTheMetricOneAtTheTruePoses) {
  Scene s;
  Map metric(MapId(0)), arbitrary(MapId(1));
  metric.SetMetric();
  const auto [m0, m1] = s.AddPair(&metric, 20, 32);
  const auto [a0, a1] = s.AddPair(&arbitrary, 36, 48);
  const Sim3d moved(0.4, Eigen::Quaterniond(Eigen::AngleAxisd(0.8, Eigen::Vector3d(0, 1, 1).normalized())),
                    Eigen::Vector3d(1.0, -2.0, 0.5));
  // Anchor 5 registered in both maps at the same place; anchor 6 misplaced by 10 cm in one.
  for (Map* map : {&metric, &arbitrary}) {
    for (const int id : {5, 6}) {
      MarkerLandmark& marker = map->mutable_marker(id);
      marker.registered = true;
      marker.world_from_marker.translation = Eigen::Vector3d(0.1 * id, 0.6, 0.75);
    }
  }
  metric.mutable_marker(6).registered = false;
  arbitrary.ApplySimilarity(moved);
  EXPECT_FALSE(CurrentMapSurvives(arbitrary, 1, metric, 0));
  EXPECT_TRUE(CurrentMapSurvives(metric, 1, arbitrary, 0));

  LoopOptions options;
  const LoopResult place = VerifyPlace(s.renderer->camera(), arbitrary, a0, metric, m1, true, options);
  std::printf("place: %d matches, %d inliers, %d projected, scale %.4f\n", place.matches, place.inliers,
              place.projection_matches, place.current_from_loop.scale());
  ASSERT_TRUE(place.accepted) << place.reason;
  EXPECT_NEAR(place.current_from_loop.scale(), 0.4, 0.01);

  const Sim3d current_from_other = CurrentWorldFromOtherWorld(arbitrary, a0, metric, place);
  EXPECT_LT(CommonAnchorDisagreement(arbitrary, metric, current_from_other), 0.4 * 0.01);
  metric.mutable_marker(6).registered = true;
  metric.mutable_marker(6).world_from_marker.translation.x() += 0.1;
  EXPECT_NEAR(CommonAnchorDisagreement(arbitrary, metric, current_from_other), 0.4 * 0.1, 0.4 * 0.01);
  const size_t points_before = metric.map_points().size() + arbitrary.map_points().size();
  const MapMergeResult merge = MergeMaps(&arbitrary, a0, &metric, place, false);
  EXPECT_TRUE(arbitrary.empty());
  EXPECT_NEAR(merge.scale, 1.0 / 0.4, 0.05);
  EXPECT_GT(merge.fused, 20);
  EXPECT_LT(metric.map_points().size(), points_before);  // duplicates fused away
  const KeyFrameId joined = merge.current_keyframe;
  EXPECT_GT(metric.keyframe(joined).covisibility.count(m1), 0u);
  EXPECT_TRUE(metric.keyframe(joined).loop_edges.count(m1));
  for (const int frame : {36, 48}) {
    const Rigid3d truth = s.renderer->Truth(frame).world_from_camera;
    const Rigid3d merged = metric.FrameCameraFromWorld(FrameId(frame))->Inverse();
    const double error = (merged.translation - truth.translation).norm();
    std::printf("frame %d after the merge: %.2f mm from the truth\n", frame, 1000 * error);
    EXPECT_LT(error, 0.01);
    EXPECT_LT(merged.rotation.angularDistance(truth.rotation), 0.01);
  }
}

}  // namespace
}  // namespace monotag
