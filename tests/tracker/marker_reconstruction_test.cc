#include <gtest/gtest.h>

#include <cmath>

#include "monotag/frontend/marker_admission.h"
#include "monotag/tracker/marker_reconstruction.h"

namespace monotag {
namespace {

const Camera kCamera(CameraModelType::kPinhole, 640, 480, {450, 450, 320, 240});

// Three markers of 0.1 m on a wall 1 m in front of the world origin, seen by a camera at
// `centre`; `shift_px` displaces a marker's detected corners (a misdetection or a marker
// that moved).
FrameMarkers Observe(int64_t frame, const Eigen::Vector3d& centre, const std::array<Eigen::Vector2d, 3>& shift_px) {
  AdmissionOptions admission;
  admission.min_contrast = 0.0;  // a flat test image has no border contrast
  const Image gray(640, 480, 1, 128);
  const Rigid3d camera_from_world(Eigen::Quaterniond::Identity(), -centre);
  FrameMarkers out;
  out.frame = frame;
  out.timestamp_ns = frame * 33'000'000;
  const Eigen::Vector3d corners[4] = {{-0.05, 0.05, 0}, {0.05, 0.05, 0}, {0.05, -0.05, 0}, {-0.05, -0.05, 0}};
  for (int id = 0; id < 3; ++id) {
    // Facing the camera (marker z towards it), tilted 30 degrees about the horizontal so
    // that every single-marker pose is resolved.
    const Eigen::Quaterniond facing(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
    const Rigid3d world_from_marker(Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX())) * facing,
                                    Eigen::Vector3d(-0.3 + 0.3 * id, 0.05 * id, 1.0));
    MarkerDetection detection;
    detection.id = id;
    for (int k = 0; k < 4; ++k)
      detection.corners_px[k] = *kCamera.Project(camera_from_world * world_from_marker * corners[k]) + shift_px[id];
    out.markers.push_back(AdmitMarker(detection, 0.1, kCamera, gray, admission));
  }
  return out;
}

// A pose that jumps from the frame before while explaining one of three visible markers is
// vetoed; the same subset without the jump is kept.
TEST(MarkerReconstruction, SubsetSwitchIsVetoedWhenItJumps) {
  const std::array<Eigen::Vector2d, 3> exact = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  const std::array<Eigen::Vector2d, 3> two_moved = {Eigen::Vector2d::Zero(), Eigen::Vector2d(35, -20),
                                                    Eigen::Vector2d(-40, 25)};
  const Eigen::Vector3d here(0.1, 0, 0), there(0.0, 0, 0);
  std::vector<FrameMarkers> frames;
  for (int f = 0; f < 6; ++f) frames.push_back(Observe(f, here, exact));
  frames.push_back(Observe(6, there, two_moved));  // 10 cm away, two markers disagree: vetoed
  frames.push_back(Observe(7, here, exact));
  frames.push_back(Observe(8, here, two_moved));   // no jump: the one agreeing marker gives it
  for (const FrameMarkers& f : frames)
    for (const AdmittedMarker& m : f.markers) {
      ASSERT_TRUE(m.accepted) << f.frame << " " << m.reason;
      ASSERT_EQ(m.ambiguity, MarkerAmbiguity::kResolved) << f.frame << " " << m.reason;
    }
  const MarkerReconstruction result = ReconstructFromMarkers(kCamera, frames, {});
  ASSERT_EQ(result.maps.size(), 1u);
  ASSERT_EQ(result.frames.size(), frames.size());
  for (int f = 0; f < 6; ++f) EXPECT_TRUE(result.frames[f].valid) << f;
  EXPECT_FALSE(result.frames[6].valid);
  EXPECT_EQ(result.frames[6].reason, "subset_switch_veto");
  EXPECT_TRUE(result.frames[7].valid);
  ASSERT_TRUE(result.frames[8].valid) << result.frames[8].reason;
  EXPECT_EQ(result.frames[8].marker_ids.size(), 1u);
  // The layout's relative camera: frame 8 sits where frame 7 does.
  EXPECT_LT((result.frames[8].world_from_camera.translation - result.frames[7].world_from_camera.translation).norm(),
            1e-3);
}

// A pose on one marker whose flip the front end resolved wrongly: it lands far from the
// frame before while the other flip lands where that frame was. Vetoed; the right flip on
// the next frame, and the same marker's pose after a real small move, are kept. (The test
// marker is large enough that its wrong flip misses its corners by pixels; the gates are
// widened to let that pose reach the veto, as a small far marker's wrong flip does.)
TEST(MarkerReconstruction, AOneMarkerPoseOnItsOtherFlipIsVetoedWhenItJumps) {
  const std::array<Eigen::Vector2d, 3> exact = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  const Eigen::Vector3d here(0.1, 0, 0);
  std::vector<FrameMarkers> frames;
  for (int f = 0; f < 6; ++f) frames.push_back(Observe(f, here, exact));
  const auto only_marker_0 = [&](int64_t frame, const Eigen::Vector3d& centre, bool swap) {
    FrameMarkers f = Observe(frame, centre, exact);
    f.markers.resize(1);
    if (swap) std::swap(f.markers[0].hypotheses[0], f.markers[0].hypotheses[1]);
    return f;
  };
  ASSERT_EQ(frames[0].markers[0].hypotheses.size(), 2u);
  frames.push_back(only_marker_0(6, here, true));
  frames.push_back(only_marker_0(7, here, false));
  frames.push_back(only_marker_0(8, here + Eigen::Vector3d(0.03, 0, 0), false));  // 3 cm: motion
  MarkerReconstructionOptions options;
  options.inlier_rms_px = 50.0;
  options.max_frame_rms_px = 50.0;
  const MarkerReconstruction result = ReconstructFromMarkers(kCamera, frames, options);
  ASSERT_EQ(result.maps.size(), 1u);
  ASSERT_EQ(result.frames.size(), frames.size());
  for (int f = 0; f < 6; ++f) EXPECT_TRUE(result.frames[f].valid) << f;
  EXPECT_FALSE(result.frames[6].valid);
  EXPECT_EQ(result.frames[6].reason, "flip_switch_veto");
  ASSERT_TRUE(result.frames[7].valid) << result.frames[7].reason;
  ASSERT_TRUE(result.frames[8].valid) << result.frames[8].reason;
  EXPECT_NEAR((result.frames[8].world_from_camera.translation - result.frames[7].world_from_camera.translation).norm(),
              0.03, 0.005);
}

}  // namespace
}  // namespace monotag
