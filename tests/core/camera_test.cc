#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>

#include "monotag/core/angles.h"
#include "monotag/core/camera.h"
#include "monotag/core/errors.h"

namespace monotag {
namespace {


// 1280x720 cameras whose horizontal field of view is 117 degrees.
Camera WideCamera(CameraModelType model) {
  const double half_fov = 58.5 * kPi / 180.0;
  switch (model) {
    case CameraModelType::kPinhole:
      return Camera(model, 1280, 720, {640.0 / std::tan(half_fov), 640.0 / std::tan(half_fov), 639.5, 359.5});
    case CameraModelType::kRadTan: {
      // Mild barrel distortion: the image edge is reached at a larger normalised radius.
      const double f = 470.0;
      return Camera(model, 1280, 720, {f, f * 1.001, 641.2, 357.9, -0.12, 0.02, 4e-4, -3e-4, -0.001});
    }
    case CameraModelType::kFisheye: {
      const double f = 640.0 / half_fov;
      return Camera(model, 1280, 720, {f, f * 0.999, 640.3, 358.8, -0.013, 0.004, -0.002, 0.0004});
    }
  }
  throw std::logic_error("unknown model");
}

std::vector<cv::Point2d> ProjectWithOpenCv(const Camera& camera,
                                           const std::vector<cv::Point3d>& points) {
  const cv::Matx33d k(camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1);
  std::vector<double> dist = camera.distortion();
  std::vector<cv::Point2d> pixels;
  if (camera.model() == CameraModelType::kFisheye) {
    cv::fisheye::projectPoints(points, pixels, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k,
                               cv::Mat(dist));
  } else {
    if (dist.empty()) dist.assign(5, 0.0);
    // OpenCV's radtan order is k1 k2 p1 p2 k3, the same as ours.
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, dist, pixels);
  }
  return pixels;
}

class CameraModelTest : public ::testing::TestWithParam<CameraModelType> {};

TEST_P(CameraModelTest, WholeImageAgreesWithOpenCvIncludingCorners) {
  const Camera camera = WideCamera(GetParam());
  std::vector<Eigen::Vector2d> pixels;
  for (int y = 0; y <= camera.height(); y += 12) {
    for (int x = 0; x <= camera.width(); x += 12) {
      pixels.emplace_back(std::min(x, camera.width() - 1), std::min(y, camera.height() - 1));
    }
  }
  // The four extreme corners of the image area.
  pixels.emplace_back(-0.5, -0.5);
  pixels.emplace_back(camera.width() - 0.5, camera.height() - 0.5);
  pixels.emplace_back(-0.5, camera.height() - 0.5);
  pixels.emplace_back(camera.width() - 0.5, -0.5);

  std::mt19937 rng(7);
  std::uniform_real_distribution<double> depth(0.2, 20.0);
  std::vector<cv::Point3d> points;
  for (const Eigen::Vector2d& pixel : pixels) {
    const auto ray = camera.Unproject(pixel);
    ASSERT_TRUE(ray.has_value()) << "pixel " << pixel.transpose();
    EXPECT_NEAR(ray->norm(), 1.0, 1e-12);
    const Eigen::Vector3d point = *ray * depth(rng);
    points.emplace_back(point.x(), point.y(), point.z());
    // Round trip through our own projection.
    const auto reprojected = camera.Project(point);
    ASSERT_TRUE(reprojected.has_value());
    EXPECT_LT((*reprojected - pixel).norm(), 1e-6) << "pixel " << pixel.transpose();
  }
  const std::vector<cv::Point2d> opencv = ProjectWithOpenCv(camera, points);
  double max_error = 0.0;
  for (size_t i = 0; i < pixels.size(); ++i) {
    max_error = std::max(max_error, std::hypot(opencv[i].x - pixels[i].x(), opencv[i].y - pixels[i].y()));
  }
  EXPECT_LT(max_error, 1e-6);
}

TEST_P(CameraModelTest, RandomPointsProjectLikeOpenCv) {
  const Camera camera = WideCamera(GetParam());
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> lateral(-1.2, 1.2);
  std::uniform_real_distribution<double> depth(0.5, 5.0);
  std::vector<cv::Point3d> points;
  std::vector<Eigen::Vector2d> ours;
  while (points.size() < 500) {
    const double z = depth(rng);
    const Eigen::Vector3d p(lateral(rng) * z, lateral(rng) * z * 0.6, z);
    const auto pixel = camera.Project(p);
    if (!pixel || !camera.IsInImage(*pixel)) continue;
    points.emplace_back(p.x(), p.y(), p.z());
    ours.push_back(*pixel);
  }
  const std::vector<cv::Point2d> opencv = ProjectWithOpenCv(camera, points);
  for (size_t i = 0; i < points.size(); ++i) {
    EXPECT_NEAR(ours[i].x(), opencv[i].x, 1e-6);
    EXPECT_NEAR(ours[i].y(), opencv[i].y, 1e-6);
  }
}

TEST_P(CameraModelTest, OutsideTheDomainIsNotProjectableNeverNan) {
  const Camera camera = WideCamera(GetParam());
  if (GetParam() != CameraModelType::kFisheye) {
    EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.1, 0.2, -1.0)).has_value());
    EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.1, 0.2, 0.0)).has_value());
  }
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.0, 0.0, -1.0)).has_value());
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.0, 0.0, 0.0)).has_value());
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(NAN, 0.0, 1.0)).has_value());
  // A sweep over all directions: every answer is either nullopt or finite.
  for (double theta = 0.0; theta <= kPi; theta += 0.01) {
    for (double phi = 0.0; phi < 2 * kPi; phi += 0.3) {
      const Eigen::Vector3d p(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                              std::cos(theta));
      const auto pixel = camera.Project(p);
      if (pixel) {
        EXPECT_TRUE(pixel->allFinite());
      }
    }
  }
  // Every pixel has a pinhole ray; distorted models cannot invert far beyond their domain.
  if (GetParam() != CameraModelType::kPinhole) {
    EXPECT_FALSE(camera.Unproject(Eigen::Vector2d(1e9, 1e9)).has_value());
  }
}

INSTANTIATE_TEST_SUITE_P(AllModels, CameraModelTest,
                         ::testing::Values(CameraModelType::kPinhole, CameraModelType::kRadTan,
                                           CameraModelType::kFisheye),
                         [](const auto& info) { return std::string(CameraModelName(info.param)); });

TEST(Camera, FoldingRadialDistortionLimitsTheDomain) {
  // k1 = -0.5: r (1 - 0.5 r^2) stops increasing at r = sqrt(2/3).
  const Camera camera(CameraModelType::kRadTan, 640, 480, {400, 400, 320, 240, -0.5, 0, 0, 0, 0});
  EXPECT_NEAR(std::sqrt(camera.max_radius2()), std::sqrt(2.0 / 3.0), 1e-3);
  EXPECT_TRUE(camera.Project(Eigen::Vector3d(0.5, 0.0, 1.0)).has_value());
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.9, 0.0, 1.0)).has_value());
}

TEST(Camera, ScalesToSameAspectAndRefusesOthers) {
  const Camera camera(CameraModelType::kPinhole, 640, 480, {500, 500, 319.5, 239.5});
  const Camera doubled = camera.ScaledTo(1280, 960);
  EXPECT_DOUBLE_EQ(doubled.fx(), 1000.0);
  EXPECT_DOUBLE_EQ(doubled.cx(), 639.5);  // the image centre stays the centre
  EXPECT_THROW(camera.ScaledTo(1280, 720), ConfigError);
}

// A calibration for another resolution is more often the wrong file than a resized video:
// scaled only when asked.
TEST(Camera, AnotherResolutionIsScaledOnlyWhenAsked) {
  const Camera camera(CameraModelType::kPinhole, 320, 240, {250, 250, 159.5, 119.5});
  EXPECT_EQ(camera.ForImageSize(320, 240, false).params(), camera.params());
  try {
    camera.ForImageSize(640, 480, false);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("320x240"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("640x480"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("--calib-scale"), std::string::npos) << error.what();
  }
  EXPECT_DOUBLE_EQ(camera.ForImageSize(640, 480, true).fx(), 500.0);
}

TEST(Camera, RejectsBadParameters) {
  EXPECT_THROW(Camera(CameraModelType::kRadTan, 640, 480, {1, 1, 1, 1}), ConfigError);
  EXPECT_THROW(Camera(CameraModelType::kPinhole, 640, 480, {-1, 1, 1, 1}), ConfigError);
  EXPECT_THROW(Camera(CameraModelType::kPinhole, 0, 480, {1, 1, 1, 1}), ConfigError);
  EXPECT_EQ(ParseCameraModel("plumb_bob"), CameraModelType::kRadTan);
  EXPECT_EQ(ParseCameraModel("equidistant"), CameraModelType::kFisheye);
  EXPECT_FALSE(ParseCameraModel("omni").has_value());
}

}  // namespace
}  // namespace monotag
