// Merging two maps of one rendered scene: a metric map and an arbitrary-scale map of a later
// stretch, built in a world moved by a known similarity. The place match must be verified,
// the arbitrary map must join the metric one (never the reverse) at the true poses, and the
// shared points must be fused so that the two parts become covisible.
#include <gtest/gtest.h>

#include "monotag/backend/marker_bundle_adjustment.h"
#include "monotag/frontend/orb_extractor.h"
#include "monotag/synth/renderer.h"
#include "monotag/synth/scenarios.h"
#include "slam/frame_tracker.h"
#include "slam/local_mapping.h"
#include "slam/loop_closing.h"
#include "slam/map_merging.h"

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

// Two metric maps that both registered anchor 5: seen sharply in three keyframes over
// 0.2 s of the current map, it joins them rigidly; the other map's cameras land where the
// anchor says. Seen in two keyframes only, it is not enough.
TEST(MapMerging, MetricMapsJoinThroughAWellSeenCommonAnchor) {
  const Camera camera(CameraModelType::kPinhole, 640, 480, {500, 500, 319.5, 239.5});
  const Rigid3d world_from_marker(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 1.0));
  const Rigid3d other_from_world(Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY())),
                                 Eigen::Vector3d(2.0, -1.0, 0.5));
  auto make_map = [&](int id, const Rigid3d& frame_from_world, int keyframes) {
    auto map = std::make_unique<Map>(MapId(id));
    map->SetMetric();
    MarkerLandmark& marker = map->mutable_marker(5);
    marker.id = 5;
    marker.side_m = 0.05;
    marker.registered = true;
    marker.world_from_marker = frame_from_world * world_from_marker;
    for (int k = 0; k < keyframes; ++k) {
      KeyFrame kf;
      kf.frame = FrameId(100 * id + k);
      kf.timestamp_ns = 100000000LL * k;
      // Cameras 5 cm apart looking at the marker from 1 m, in the map's own frame.
      const Rigid3d camera_from_world(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-0.05 * k, 0, 0));
      kf.camera_from_world = camera_from_world * frame_from_world.Inverse();
      KeyFrameMarker o;
      o.id = 5;
      o.side_m = 0.05;
      const auto corners = MarkerCornersInMarker(0.05);
      for (int c = 0; c < 4; ++c)
        o.corners_px[c] = *camera.Project(kf.camera_from_world * (marker.world_from_marker * corners[c]));
      kf.markers.push_back(o);
      const KeyFrameId kid = map->AddKeyFrame(kf);
      map->SetFrameAnchor(kf.frame, {kid, Rigid3d()});
    }
    return map;
  };
  auto other = make_map(0, other_from_world, 2);
  auto current = make_map(1, Rigid3d(), 3);
  EXPECT_EQ(CommonAnchorForMerge(camera, *current, *other, {}), 5);
  auto thin = make_map(2, Rigid3d(), 2);
  EXPECT_EQ(CommonAnchorForMerge(camera, *thin, *other, {}), -1);

  const Sim3d current_from_other = CurrentWorldFromOtherWorldThroughAnchor(*current, *other, 5);
  EXPECT_LT(CommonAnchorDisagreement(*current, *other, current_from_other), 1e-9);
  const MapMergeResult merge =
      MergeMapsThroughAnchor(current.get(), current->keyframes().rbegin()->first, other.get(), 5, false);
  EXPECT_TRUE(current->empty());
  EXPECT_EQ(other->keyframes().size(), 5u);
  EXPECT_DOUBLE_EQ(merge.scale, 1.0);
  // Frame 101 (the current map's second camera) is now in the other map's world.
  const Rigid3d merged = *other->FrameCameraFromWorld(FrameId(101));
  const Rigid3d truth = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-0.05, 0, 0)) * other_from_world.Inverse();
  EXPECT_LT((merged.translation - truth.translation).norm(), 1e-9);
  EXPECT_LT(merged.rotation.angularDistance(truth.rotation), 1e-9);
}

}  // namespace
}  // namespace monotag
