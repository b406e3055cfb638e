#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "monotag/core/angles.h"
#include "monotag/frontend/orb_extractor.h"
#include "monotag/frontend/orb_matcher.h"
#include "monotag/frontend/recording.h"
#include "slam/two_view_initializer.h"

namespace monotag {
namespace {


struct Views {
  std::vector<Eigen::Vector2d> first, second;
};

Views Project(const Camera& camera, const std::vector<Eigen::Vector3d>& points, const Rigid3d& second_from_first,
              double noise_px, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px);
  Views views;
  for (const auto& p : points) {
    const auto a = camera.Project(p), b = camera.Project(second_from_first * p);
    if (!a || !b || !camera.IsInImage(*a) || !camera.IsInImage(*b)) continue;
    views.first.push_back(*a + Eigen::Vector2d(noise(rng), noise(rng)));
    views.second.push_back(*b + Eigen::Vector2d(noise(rng), noise(rng)));
  }
  return views;
}

std::vector<Eigen::Vector3d> Cloud(uint32_t seed, bool planar) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 300; ++i) {
    const double x = 1.5 * u(rng), y = 1.0 * u(rng);
    points.emplace_back(x, y, planar ? 2.5 + 0.3 * x : 3.0 + u(rng));
  }
  return points;
}

const Rigid3d kMotion(Eigen::Quaterniond(Eigen::AngleAxisd(0.06, Eigen::Vector3d(0.2, 1, 0.1).normalized())),
                      Eigen::Vector3d(-0.15, 0.02, 0.03));

void ExpectRecovers(const Camera& camera, bool planar) {
  const Views views = Project(camera, Cloud(3, planar), kMotion, 0.3, 4);
  const TwoViewResult result = InitializeTwoView(camera, views.first, views.second, {});
  ASSERT_TRUE(result.success) << result.reason << " (" << result.num_points << " points, parallax "
                              << result.parallax_deg << ")";
  EXPECT_GE(result.num_points, 50);
  // Angular noise is 0.3 px / f: bounds scale with the pixel's angle (0.3 deg at f = 450).
  const double pixel_scale = 450.0 / camera.fx();
  const double rotation_error = RotationAngleBetween(result.second_from_first.rotation, kMotion.rotation) * kRadToDeg;
  const double direction = std::acos(std::clamp(result.second_from_first.translation.dot(kMotion.translation.normalized()), -1.0, 1.0)) * kRadToDeg;
  std::printf("%s %s: %d points, model %s, parallax %.2f deg, rotation error %.3f deg, direction error %.3f deg\n",
              CameraModelName(camera.model()), planar ? "plane" : "cloud", result.num_points, result.model.c_str(),
              result.parallax_deg, rotation_error, direction);
  EXPECT_LT(rotation_error, 0.3 * pixel_scale);
  EXPECT_LT(direction, 2.0 * pixel_scale) << result.model;
}

TEST(TwoViewInitializer, RecoversMotionOfAGeneralSceneAndAPlane) {
  const Camera pinhole(CameraModelType::kPinhole, 640, 480, {450, 450, 319.5, 239.5});
  const Camera fisheye(CameraModelType::kFisheye, 640, 480, {300, 300, 319.5, 239.5, 0.02, -0.006, 0.001, -0.0002});
  ExpectRecovers(pinhole, false);
  ExpectRecovers(pinhole, true);
  ExpectRecovers(fisheye, false);
}

TEST(TwoViewInitializer, RefusesWithoutParallax) {
  const Camera camera(CameraModelType::kPinhole, 640, 480, {450, 450, 319.5, 239.5});
  const Rigid3d still(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.0005, 0, 0));
  const Views a = Project(camera, Cloud(5, false), still, 0.3, 6);
  const TwoViewResult stationary = InitializeTwoView(camera, a.first, a.second, {});
  EXPECT_FALSE(stationary.success);
  const Rigid3d rotation_only(Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY())), Eigen::Vector3d::Zero());
  const Views b = Project(camera, Cloud(7, false), rotation_only, 0.3, 8);
  const TwoViewResult rotating = InitializeTwoView(camera, b.first, b.second, {});
  EXPECT_FALSE(rotating.success) << rotating.model << " " << rotating.parallax_deg;
  std::printf("stationary: %s, rotation only: %s\n", stationary.reason.c_str(), rotating.reason.c_str());
}

// The start of EuRoC V1_01 (every 5th frame): the camera moves < 4 mm in 4.5 s. No parallax, no pose.
TEST(TwoViewInitializer, RefusesOnTheStationaryEurocStart) {
  const std::string path = std::string(MONOTAG_DATA_DIR) + "/euroc_v101_micro";
  Recording recording = OpenRecording(path, {});
  std::vector<Image> frames;
  RecordingFrame frame;
  while (recording.frames->Next(&frame)) frames.push_back(frame.image);
  const OrbExtractor extractor;
  const OrbFeatures first = extractor.Extract(frames.front(), nullptr, &*recording.camera);
  int refused = 0, tried = 0;
  for (size_t k = 2; k < frames.size(); k += 4) {  // 0.5 s to 4.5 s after the first
    const OrbFeatures later = extractor.Extract(frames[k], nullptr, &*recording.camera);
    const auto matches = MatchBruteForce(first.descriptors, later.descriptors);
    std::vector<Eigen::Vector2d> a, b;
    for (const auto& m : matches) {
      a.push_back(first.keypoints[m.first].pixel);
      b.push_back(later.keypoints[m.second].pixel);
    }
    const TwoViewResult result = InitializeTwoView(*recording.camera, a, b, {});
    ++tried;
    refused += !result.success;
    std::printf("frame 0 vs %zu: %zu matches, %s\n", k, matches.size(), result.reason.c_str());
  }
  EXPECT_EQ(refused, tried);
}

}  // namespace
}  // namespace monotag
