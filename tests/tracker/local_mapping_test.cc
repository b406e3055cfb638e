// Local mapping on rendered keyframes with true poses: triangulated points land on the true
// surfaces, and local BA pulls a perturbed keyframe back.
#include <gtest/gtest.h>

#include <algorithm>

#include "monotag/frontend/orb_extractor.h"
#include "monotag/synth/renderer.h"
#include "monotag/synth/scenarios.h"
#include "slam/frame_tracker.h"
#include "slam/local_mapping.h"

namespace monotag {
namespace {

struct Fixture {
  synth::Scene scene = synth::MakeScenario("no_markers", 3);
  std::unique_ptr<synth::Renderer> renderer = std::make_unique<synth::Renderer>(scene, 2);
  Map map{MapId(0)};

  KeyFrameId AddKeyFrame(int frame) {
    const OrbFeatures features = OrbExtractor().Extract(renderer->Render(frame), nullptr, &renderer->camera());
    KeyFrame kf;
    kf.frame = FrameId(frame);
    kf.camera_from_world = renderer->Truth(frame).world_from_camera.Inverse();
    kf.keypoints = ToKeyPointObservations(features);
    return map.AddKeyFrame(kf);
  }
};

TEST(LocalMapping, TriangulatesOntoTheTrueSurfacesAndRefines) {
  Fixture f;
  const KeyFrameId a = f.AddKeyFrame(20);
  const KeyFrameId b = f.AddKeyFrame(32);
  const int created = TriangulateNewPoints(f.renderer->camera(), &f.map, b, {a});
  std::vector<double> errors;
  const Rigid3d world_from_b = f.map.keyframe(b).camera_from_world.Inverse();
  for (const auto& [id, point] : f.map.map_points()) {
    const int index = point.observations.at(b);
    const synth::ProbeHit hit = f.renderer->Probe(32, f.map.keyframe(b).keypoints[index].pixel);
    if (hit.primitive < 0) continue;
    const Eigen::Vector3d truth = world_from_b * (f.map.keyframe(b).keypoints[index].bearing * hit.depth_m);
    errors.push_back((point.position_world - truth).norm());
  }
  std::sort(errors.begin(), errors.end());
  ASSERT_FALSE(errors.empty());
  std::printf("triangulated %d points, median error %.2f mm, p90 %.2f mm\n", created, 1000 * errors[errors.size() / 2],
              1000 * errors[errors.size() * 9 / 10]);
  EXPECT_GE(created, 200);
  EXPECT_LT(errors[errors.size() / 2], 0.01);
  EXPECT_EQ(f.map.keyframe(a).covisibility.at(b), created);

  // Perturb the second keyframe by 1 cm; local BA (first keyframe = gauge) brings it back.
  const Rigid3d truth_b = f.map.keyframe(b).camera_from_world;
  f.map.mutable_keyframe(b).camera_from_world =
      Rigid3d(truth_b.rotation, truth_b.translation + Eigen::Vector3d(0.01, -0.005, 0.003));
  const LocalBundleResult result = LocalBundleAdjustment(f.renderer->camera(), &f.map, b);
  EXPECT_EQ(result.free_keyframes, 1);
  const double error = (f.map.keyframe(b).camera_from_world.Inverse().translation - truth_b.Inverse().translation).norm();
  std::printf("local BA: %d points, removed %d observations, keyframe error %.2f mm\n", result.points,
              result.removed_observations, error * 1000);
  EXPECT_LT(error, 0.003);
  EXPECT_EQ(f.map.keyframe(a).camera_from_world.translation, f.renderer->Truth(20).world_from_camera.Inverse().translation);
}

// One point behind the cameras (a bad merge or association) must not stop the window's
// solve: Ceres fails a problem whose cost cannot be evaluated at the start.
TEST(LocalMapping, APointBehindTheCamerasIsDroppedAndTheWindowStillSolved) {
  Fixture f;
  const KeyFrameId a = f.AddKeyFrame(20);
  const KeyFrameId b = f.AddKeyFrame(32);
  ASSERT_GE(TriangulateNewPoints(f.renderer->camera(), &f.map, b, {a}), 200);
  const MapPointId bad = f.map.map_points().begin()->first;
  const Eigen::Vector3d centre_b = f.map.keyframe(b).camera_from_world.Inverse().translation;
  Eigen::Vector3d& x = f.map.mutable_map_point(bad).position_world;
  x = 2.0 * centre_b - x;  // mirrored through the camera centre: behind it
  ASSERT_LT((f.map.keyframe(b).camera_from_world * x).z(), 0.0);
  const Rigid3d truth_b = f.map.keyframe(b).camera_from_world;
  f.map.mutable_keyframe(b).camera_from_world =
      Rigid3d(truth_b.rotation, truth_b.translation + Eigen::Vector3d(0.01, -0.005, 0.003));
  const LocalBundleResult result = LocalBundleAdjustment(f.renderer->camera(), &f.map, b);
  EXPECT_EQ(result.free_keyframes, 1);
  EXPECT_GE(result.removed_observations, 1);
  EXPECT_FALSE(f.map.HasMapPoint(bad));
  const double error = (f.map.keyframe(b).camera_from_world.Inverse().translation - truth_b.Inverse().translation).norm();
  EXPECT_LT(error, 0.003);
}

}  // namespace
}  // namespace monotag

namespace monotag {
namespace {

// Recent points must prove themselves; old ones are left alone whatever their record.
TEST(LocalMapping, CullingRemovesRecentPointsThatAreNotFoundAgain) {
  Map map{MapId(0)};
  std::vector<KeyFrameId> kfs;
  for (int i = 0; i < 6; ++i) {
    KeyFrame kf;
    kf.frame = FrameId(i);
    kf.keypoints.resize(10);
    kfs.push_back(map.AddKeyFrame(kf));
  }
  auto add_point = [&](int reference, std::vector<int> observers, int visible, int found) {
    const MapPointId p = map.AddMapPoint(Eigen::Vector3d(0, 0, 1), {}, kfs[reference]);
    for (const int k : observers) map.AddObservation(kfs[k], static_cast<int>(map.map_points().size()) - 1, p);
    map.mutable_map_point(p).times_visible = visible;
    map.mutable_map_point(p).times_found = found;
    return p;
  };
  const MapPointId unconfirmed = add_point(3, {3, 4}, 4, 4);       // two views, two keyframes later
  const MapPointId confirmed = add_point(3, {3, 4, 5}, 4, 4);      // seen again by keyframe 5
  const MapPointId rarely_found = add_point(4, {4, 5}, 12, 2);     // predicted often, rarely matched
  const MapPointId young = add_point(4, {4, 5}, 2, 2);             // one keyframe old: still on trial
  const MapPointId old = add_point(0, {0, 1}, 20, 1);              // beyond the recent window
  for (const KeyFrameId k : kfs) map.UpdateConnections(k);
  EXPECT_EQ(CullRecentMapPoints(&map, kfs[5]), 2);
  EXPECT_FALSE(map.HasMapPoint(unconfirmed));
  EXPECT_FALSE(map.HasMapPoint(rarely_found));
  EXPECT_TRUE(map.HasMapPoint(confirmed));
  EXPECT_TRUE(map.HasMapPoint(young));
  EXPECT_TRUE(map.HasMapPoint(old));
  EXPECT_FALSE(map.keyframe(kfs[3]).point_of_keypoint[0].valid());
  EXPECT_EQ(map.keyframe(kfs[4]).covisibility.count(kfs[3]), 1u);  // still through `confirmed`
}

}  // namespace
}  // namespace monotag

namespace monotag {
namespace {

// Five keyframes that all see the same points: the middle ones are redundant, unless one
// holds the only other sightings of a marker.
TEST(LocalMapping, RedundantKeyFramesGoUnlessTheyCarryMarkerEvidence) {
  for (const bool marker_in_two : {false, true}) {
    Map map{MapId(0)};
    std::vector<KeyFrameId> kfs;
    for (int i = 0; i < 5; ++i) {
      KeyFrame kf;
      kf.frame = FrameId(10 * i);
      kf.keypoints.resize(20);
      if (marker_in_two && i == 2) {
        KeyFrameMarker marker;
        marker.id = 7;
        marker.corners_px.fill(Eigen::Vector2d::Zero());  // Eigen leaves them uninitialised
        kf.markers.push_back(marker);
      }
      kfs.push_back(map.AddKeyFrame(kf));
      map.SetFrameAnchor(FrameId(10 * i + 1), {kfs.back(), Rigid3d()});
    }
    for (int p = 0; p < 20; ++p) {
      const MapPointId point = map.AddMapPoint(Eigen::Vector3d(p, 0, 5), {}, kfs[0]);
      for (const KeyFrameId k : kfs) map.AddObservation(k, p, point);
    }
    for (const KeyFrameId k : kfs) map.UpdateConnections(k);
    std::vector<KeyFrameId> seen;
    const int erased = CullRedundantKeyFrames(&map, kfs[4], {kfs[3]}, {},
                                              [&](const KeyFrame& victim) { seen.push_back(victim.id); });
    if (marker_in_two) {
      EXPECT_EQ(erased, 1);
      EXPECT_EQ(seen, std::vector<KeyFrameId>{kfs[1]});
      EXPECT_TRUE(map.HasKeyFrame(kfs[2]));
    } else {
      EXPECT_EQ(erased, 2);
      EXPECT_EQ(seen, (std::vector<KeyFrameId>{kfs[1], kfs[2]}));
    }
    EXPECT_TRUE(map.HasKeyFrame(kfs[0]) && map.HasKeyFrame(kfs[3]) && map.HasKeyFrame(kfs[4]));
    // Frames anchored on an erased keyframe keep a pose.
    EXPECT_TRUE(map.FrameCameraFromWorld(FrameId(11)).has_value());
    EXPECT_EQ(map.map_point(map.keyframe(kfs[4]).point_of_keypoint[0]).observations.size(), marker_in_two ? 4u : 3u);
  }
}

}  // namespace
}  // namespace monotag
