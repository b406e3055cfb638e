// Tracking a rendered frame against a map built from another frame with exact depth.
#include <gtest/gtest.h>

#include "monotag/core/angles.h"
#include "monotag/synth/renderer.h"
#include "monotag/synth/scenarios.h"
#include "slam/frame_tracker.h"

namespace monotag {
namespace {


struct Fixture {
  synth::Scene scene = synth::MakeScenario("no_markers", 2);
  std::unique_ptr<synth::Renderer> renderer = std::make_unique<synth::Renderer>(scene, 2);
  OrbExtractor extractor;
  Map map{MapId(0)};
  std::vector<MapPointId> points;

  // One keyframe at `frame` whose keypoints get map points at their true 3-D positions.
  explicit Fixture(int frame) {
    const OrbFeatures features = extractor.Extract(renderer->Render(frame), nullptr, &renderer->camera());
    KeyFrame kf;
    kf.frame = FrameId(frame);
    kf.camera_from_world = renderer->Truth(frame).world_from_camera.Inverse();
    kf.keypoints = ToKeyPointObservations(features);
    const KeyFrameId id = map.AddKeyFrame(kf);
    const Rigid3d world_from_camera = kf.camera_from_world.Inverse();
    for (size_t i = 0; i < features.keypoints.size(); ++i) {
      const synth::ProbeHit hit = renderer->Probe(frame, features.keypoints[i].pixel);
      if (hit.primitive < 0) continue;
      const MapPointId p = map.AddMapPoint(world_from_camera * (features.bearings[i] * hit.depth_m),
                                           features.descriptors[i], id);
      map.AddObservation(id, static_cast<int>(i), p);
      points.push_back(p);
    }
  }
};

TEST(FrameTracker, RecoversThePoseOfALaterFrame) {
  Fixture f(20);
  const int frame = 26;
  const OrbFeatures features = f.extractor.Extract(f.renderer->Render(frame), nullptr, &f.renderer->camera());
  // The prediction is the keyframe's pose: the frame moved on by 0.2 s since.
  const Rigid3d predicted = f.map.keyframe(KeyFrameId(0)).camera_from_world;
  const FrameTrackingResult result = TrackFrame(f.renderer->camera(), f.map, f.points, features, predicted);
  ASSERT_TRUE(result.ok) << result.reason << " matches " << result.matches;
  const Rigid3d truth = f.renderer->Truth(frame).world_from_camera.Inverse();
  const double position_error = (result.camera_from_world.Inverse().translation - truth.Inverse().translation).norm();
  const double rotation_error = RotationAngleBetween(result.camera_from_world.rotation, truth.rotation) * kRadToDeg;
  std::printf("tracked: %d matches, %d inliers, error %.2f mm / %.3f deg\n", result.matches, result.inliers,
              position_error * 1000, rotation_error);
  EXPECT_GE(result.inliers, 200);
  EXPECT_LT(position_error, 0.005);
  EXPECT_LT(rotation_error, 0.2);
}

TEST(FrameTracker, ABlankFrameIsNotTracked) {
  Fixture f(20);
  const Image blank(640, 480, 1, 0);
  const OrbFeatures features = f.extractor.Extract(blank, nullptr, &f.renderer->camera());
  const FrameTrackingResult result =
      TrackFrame(f.renderer->camera(), f.map, f.points, features, f.map.keyframe(KeyFrameId(0)).camera_from_world);
  EXPECT_FALSE(result.ok);
  EXPECT_EQ(result.reason, "too_few_matches");
}

}  // namespace
}  // namespace monotag
