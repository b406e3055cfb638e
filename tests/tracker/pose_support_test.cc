// The support of a published pose: residual RMS and confidence from ORB matches and anchors.
#include <gtest/gtest.h>

#include "slam/pose_support.h"

namespace monotag {
namespace {

const Camera kCamera(CameraModelType::kPinhole, 640, 480, {450, 450, 320, 240});

// `count` map points in front of an identity camera, observed `offset_px` to the right of
// their projection at `octave`.
struct Observed {
  Map map{MapId(0)};
  std::vector<OrbKeypoint> keypoints;
  std::vector<std::pair<int, MapPointId>> matches;

  Observed(int count, double offset_px, int octave) {
    for (int i = 0; i < count; ++i) {
      const Eigen::Vector3d point(0.01 * (i % 20) - 0.1, 0.01 * (i / 20) - 0.05, 1.0 + 0.01 * i);
      const MapPointId id = map.AddMapPoint(point, OrbDescriptor{}, KeyFrameId());
      OrbKeypoint k;
      k.pixel = *kCamera.Project(point) + Eigen::Vector2d(offset_px, 0.0);
      k.octave = octave;
      keypoints.push_back(k);
      matches.push_back({i, id});
    }
  }
};

TEST(PoseSupport, OrbConfidenceGrowsWithInliersAndFallsWithTheResidual) {
  SupportOptions options;  // full support 80 inliers, gate sqrt(5.991) = 2.448 sigmas
  const auto measure = [&](int count, double offset_px, int octave) {
    const Observed o(count, offset_px, octave);
    SupportMeter meter;
    meter.AddPoints(kCamera, o.map, o.keypoints, o.matches, Rigid3d(), 1.2);
    return meter.Result(options);
  };
  const PoseSupport exact = measure(40, 0.0, 0);
  EXPECT_NEAR(exact.rms_px, 0.0, 1e-9);
  EXPECT_NEAR(exact.confidence, 0.5, 1e-9);  // half the full support
  EXPECT_NEAR(measure(200, 0.0, 0).confidence, 1.0, 1e-9);
  const PoseSupport off = measure(80, 1.0, 0);
  EXPECT_NEAR(off.rms_px, 1.0, 1e-9);
  EXPECT_NEAR(off.confidence, 1.0 - 1.0 / std::sqrt(5.991), 1e-9);
  // The same pixel residual at octave 2 is 1 / 1.44 sigma: more confidence, same rms_px.
  const PoseSupport coarse = measure(80, 1.0, 2);
  EXPECT_NEAR(coarse.rms_px, 1.0, 1e-9);
  EXPECT_NEAR(coarse.confidence, 1.0 - 1.0 / 1.44 / std::sqrt(5.991), 1e-9);
  EXPECT_NEAR(measure(80, 3.0, 0).confidence, 0.0, 1e-12);  // beyond the gate
}

TEST(PoseSupport, AnchorsCountTheShareOfVisibleAnchorsAndTheLargerConfidenceWins) {
  SupportOptions options;  // marker gate 2.5 px
  SupportMeter anchors;
  anchors.AddAnchors(2, 4, 0.5);
  const PoseSupport a = anchors.Result(options);
  EXPECT_NEAR(a.rms_px, 0.5, 1e-9);
  EXPECT_NEAR(a.confidence, 0.5 * (1.0 - 0.5 / 2.5), 1e-9);

  const Observed o(20, 1.0, 0);  // alone: 0.25 * (1 - 1 / 2.448)
  SupportMeter both;
  both.AddPoints(kCamera, o.map, o.keypoints, o.matches, Rigid3d(), 1.2);
  both.AddAnchors(2, 2, 0.5);
  const PoseSupport b = both.Result(options);
  EXPECT_NEAR(b.rms_px, std::sqrt((20 * 1.0 + 8 * 0.25) / 28.0), 1e-9);  // over all 28 observations
  EXPECT_NEAR(b.confidence, 1.0 - 0.5 / 2.5, 1e-9);

  EXPECT_EQ(SupportMeter().Result(options).confidence, 0.0);  // nothing carries the pose
}

}  // namespace
}  // namespace monotag
