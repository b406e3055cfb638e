#include <gtest/gtest.h>

#include "metric/marker_tracking.h"

namespace monotag {
namespace {

const Camera kCamera(CameraModelType::kPinhole, 640, 480, {450, 450, 320, 240});

// Three registered anchors on a wall 1 m in front of the camera at the origin.
struct Scene {
  Map map{MapId(0)};
  Rigid3d camera_from_world;  // identity: the world is the camera's frame
  Scene() {
    map.SetMetric();
    for (int id = 0; id < 3; ++id) {
      MarkerLandmark& m = map.mutable_marker(id);
      m.id = id;
      m.side_m = 0.1;
      m.registered = true;
      m.world_from_marker = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-0.3 + 0.3 * id, 0.05 * id, 1.0));
    }
  }
  KeyFrameMarker Observe(int id, const Eigen::Vector2d& shift_px) const {
    KeyFrameMarker o;
    o.id = id;
    o.side_m = 0.1;
    o.resolved = true;
    const Rigid3d camera_from_marker = camera_from_world * map.markers().at(id).world_from_marker;
    o.camera_from_marker = {camera_from_marker};
    const Eigen::Vector3d corners[4] = {{-0.05, 0.05, 0}, {0.05, 0.05, 0}, {0.05, -0.05, 0}, {-0.05, -0.05, 0}};
    for (int k = 0; k < 4; ++k) o.corners_px[k] = *kCamera.Project(camera_from_marker * corners[k]) + shift_px;
    return o;
  }
};

TEST(PoseFromMarkers, AllAnchorsAgreeGivesTheTruePose) {
  const Scene scene;
  const std::vector<KeyFrameMarker> seen = {scene.Observe(0, {0, 0}), scene.Observe(1, {0, 0}), scene.Observe(2, {0, 0})};
  const MarkerPose pose = PoseFromMarkers(kCamera, scene.map, seen, std::nullopt, {});
  ASSERT_TRUE(pose.ok) << pose.reason;
  EXPECT_LT(pose.camera_from_world.translation.norm(), 1e-6);
  EXPECT_EQ(pose.marker_ids.size(), 3u);
}

// Two of three anchors contradict the third (moved, misdetected): the pose explaining only
// one of them is refused when it jumps from the prediction, accepted when it does not.
TEST(PoseFromMarkers, SubsetSwitchIsVetoedWhenItJumps) {
  const Scene scene;
  const std::vector<KeyFrameMarker> seen = {scene.Observe(0, {0, 0}), scene.Observe(1, {35, -20}),
                                            scene.Observe(2, {-40, 25})};
  const Rigid3d far_prediction(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.1, 0, 0));
  const MarkerPose vetoed = PoseFromMarkers(kCamera, scene.map, seen, far_prediction, {});
  EXPECT_FALSE(vetoed.ok);
  EXPECT_EQ(vetoed.reason, "subset_switch_veto");
  const Rigid3d near_prediction(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.01, 0, 0));
  const MarkerPose kept = PoseFromMarkers(kCamera, scene.map, seen, near_prediction, {});
  ASSERT_TRUE(kept.ok) << kept.reason;
  EXPECT_EQ(kept.marker_ids, std::vector<int>({0}));
  EXPECT_LT(kept.camera_from_world.translation.norm(), 1e-4);
}

}  // namespace
}  // namespace monotag
