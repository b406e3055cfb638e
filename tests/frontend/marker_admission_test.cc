// Admission on exact renders: quality gates and the IPPE ambiguity rule.
#include <gtest/gtest.h>

#include "monotag/core/angles.h"
#include "monotag/frontend/marker_admission.h"
#include "monotag/plugins/detector_registry.h"
#include "monotag/synth/renderer.h"

namespace monotag {
namespace {


// A textured wall and floor, one 48 mm marker, and a camera gliding past it.
synth::Scene OneMarkerScene(const Rigid3d& world_from_marker, const Eigen::Vector3d& eye, const Eigen::Vector3d& sweep) {
  synth::Scene scene;
  scene.name = "one_marker";
  scene.frames = 60;
  scene.camera.hfov_deg = 70.0;
  synth::SurfaceSpec wall;
  wall.name = "wall";
  Eigen::Matrix3d axes;
  axes << Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitY();
  wall.world_from_surface = Rigid3d(Eigen::Quaterniond(axes), Eigen::Vector3d(0, 2.0, 1.35));
  wall.width_m = wall.height_m = 2.7;
  synth::SurfaceSpec floor;
  floor.name = "floor";
  floor.world_from_surface = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0.5, 0.75));
  floor.width_m = floor.height_m = 3.0;
  floor.texture.seed = 2;
  scene.surfaces = {wall, floor};
  synth::MarkerSpec marker;
  marker.id = 3;
  marker.side_m = 0.048;
  marker.parent_from_marker = world_from_marker;
  scene.markers = {marker};
  const Eigen::Vector3d target = world_from_marker.translation;
  for (int i = 0; i < 3; ++i) {
    synth::CameraWaypoint w;
    w.t_s = i;
    w.position_m = eye + (i - 1.0) * sweep;
    w.look_at_m = target;
    scene.camera_path.push_back(w);
  }
  return scene;
}

struct AmbiguityCounts {
  int admitted = 0, unresolved = 0, resolved_right = 0, resolved_wrong = 0;
};

AmbiguityCounts Classify(const synth::Scene& scene) {
  const synth::Renderer renderer(scene, 2);
  auto detector = CreateMarkerDetector("aruco", nlohmann::json::object());
  AmbiguityCounts counts;
  for (int frame = 0; frame < scene.frames; ++frame) {
    const Image image = renderer.Render(frame);
    const Rigid3d truth = renderer.Truth(frame).world_from_camera.Inverse() * scene.markers[0].parent_from_marker;
    for (const MarkerDetection& d : detector->Detect(image)) {
      if (d.id != 3) continue;
      const AdmittedMarker m = AdmitMarker(d, 0.048, renderer.camera(), image, {});
      if (!m.accepted) continue;
      ++counts.admitted;
      if (m.ambiguity == MarkerAmbiguity::kUnresolved) {
        ++counts.unresolved;
        continue;
      }
      const double angle = RotationAngleBetween(m.best()->camera_from_marker.rotation, truth.rotation) * kRadToDeg;
      ++(angle < 3.0 ? counts.resolved_right : counts.resolved_wrong);
    }
  }
  std::printf("admitted %d, unresolved %d, resolved right %d, wrong %d\n", counts.admitted, counts.unresolved,
              counts.resolved_right, counts.resolved_wrong);
  return counts;
}

TEST(MarkerAdmission, SmallFarFrontoParallelMarkerIsUnresolved) {
  Eigen::Matrix3d axes;  // on the wall, facing -y, upright
  axes << Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitY();
  const Rigid3d world_from_marker(Eigen::Quaterniond(axes), Eigen::Vector3d(0, 1.999, 1.0));
  const AmbiguityCounts counts = Classify(OneMarkerScene(world_from_marker, {0, 0.6, 1.0}, {0.03, 0, 0.01}));
  ASSERT_GE(counts.admitted, 50);
  EXPECT_GE(counts.unresolved, 0.8 * counts.admitted);
  // Whatever is called resolved must be right: an unresolved marker never seeds a pose.
  EXPECT_EQ(counts.resolved_wrong, 0);
}

TEST(MarkerAdmission, ObliqueCloseViewsPickTheTrueBranch) {
  const Rigid3d world_from_marker(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ())),
                                  Eigen::Vector3d(0, 0.5, 0.75));
  const double incidence = 50.0 / kRadToDeg;
  const Eigen::Vector3d eye = Eigen::Vector3d(0, 0.5, 0.75) +
                              0.35 * Eigen::Vector3d(0, -std::sin(incidence), std::cos(incidence));
  const AmbiguityCounts counts = Classify(OneMarkerScene(world_from_marker, eye, {0.08, 0, 0.02}));
  ASSERT_GE(counts.admitted, 55);
  EXPECT_GE(counts.resolved_right, 0.99 * counts.admitted);
}

TEST(MarkerAdmission, QualityGatesCarryReasons) {
  const Camera camera(CameraModelType::kPinhole, 640, 480, {500, 500, 319.5, 239.5});
  const Image gray(640, 480, 1, 128);  // no contrast anywhere
  MarkerDetection d;
  d.id = 1;
  d.corners_px = {Eigen::Vector2d(1, 1), Eigen::Vector2d(41, 1), Eigen::Vector2d(41, 41), Eigen::Vector2d(1, 41)};
  EXPECT_EQ(AdmitMarker(d, 0.05, camera, gray, {}).reason, "border");
  d.corners_px = {Eigen::Vector2d(100, 100), Eigen::Vector2d(105, 100), Eigen::Vector2d(105, 105), Eigen::Vector2d(100, 105)};
  EXPECT_EQ(AdmitMarker(d, 0.05, camera, gray, {}).reason, "too_small");
  d.corners_px = {Eigen::Vector2d(100, 100), Eigen::Vector2d(160, 100), Eigen::Vector2d(160, 160), Eigen::Vector2d(100, 160)};
  const AdmittedMarker flat = AdmitMarker(d, 0.05, camera, gray, {});
  EXPECT_FALSE(flat.accepted);
  EXPECT_EQ(flat.reason, "contrast");
  EXPECT_EQ(flat.ambiguity, MarkerAmbiguity::kAssistOnly);
  // A square seen head-on gives a pose at depth f * side / side_px = 500 * 0.05 / 60.
  ASSERT_NE(flat.best(), nullptr);
  EXPECT_NEAR(flat.best()->camera_from_marker.translation.z(), 500 * 0.05 / 60, 1e-6);
  EXPECT_LT(flat.rms_px, 1e-6);
  // A quadrilateral that is no square's projection fits badly.
  d.corners_px = {Eigen::Vector2d(100, 100), Eigen::Vector2d(190, 100), Eigen::Vector2d(160, 160), Eigen::Vector2d(100, 130)};
  EXPECT_EQ(AdmitMarker(d, 0.05, camera, gray, {}).reason, "corner_rms");
}

// The covariance's Jacobian differentiates only the projection (a point moves by
// rho + phi x X under a left perturbation): it must match differences of the perturbed pose
// itself, through a distorting lens.
TEST(MarkerAdmission, PoseCovarianceMatchesThePerturbedPoseJacobian) {
  const Camera camera(CameraModelType::kRadTan, 640, 480,
                      {500, 505, 322, 241, -0.28, 0.09, 0.001, -0.0005, 0.0});
  const Rigid3d camera_from_marker =
      Rigid3d::Exp((Vector6d() << 0.08, -0.05, 0.6, 0.4, -0.3, 0.2).finished());
  const double side_m = 0.05, sigma_px = 0.3, step = 1e-6;
  const double h = side_m / 2;
  const std::vector<Eigen::Vector3d> corners = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
  Eigen::Matrix<double, 8, 6> jacobian;
  for (int j = 0; j < 6; ++j) {
    const Vector6d delta = step * Vector6d::Unit(j);
    for (int k = 0; k < 4; ++k) {
      const auto plus = camera.Project(Rigid3d::Exp(delta) * camera_from_marker * corners[k]);
      const auto minus = camera.Project(Rigid3d::Exp(-delta) * camera_from_marker * corners[k]);
      ASSERT_TRUE(plus && minus);
      jacobian.block<2, 1>(2 * k, j) = (*plus - *minus) / (2 * step);
    }
  }
  const Matrix6d expected =
      (jacobian.transpose() * jacobian / (sigma_px * sigma_px)).ldlt().solve(Matrix6d::Identity());
  const Matrix6d covariance = MarkerPoseCovariance(camera, camera_from_marker, side_m, sigma_px);
  EXPECT_LT((covariance - expected).norm(), 1e-4 * expected.norm()) << covariance << "\n\n" << expected;
}

}  // namespace
}  // namespace monotag
