#include "monotag/frontend/marker_admission.h"

#include <cmath>
#include <limits>
#include <Eigen/Eigenvalues>
#include <opencv2/calib3d.hpp>

#include "monotag/core/angles.h"

namespace monotag {
namespace {


std::array<Eigen::Vector3d, 4> CanonicalCorners(double side_m) {
  const double h = side_m / 2.0;
  return {Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0), Eigen::Vector3d(h, -h, 0), Eigen::Vector3d(-h, -h, 0)};
}

double SampleGray(const Image& image, const Eigen::Vector2d& p) {
  const int x = std::clamp(static_cast<int>(std::lround(p.x())), 0, image.width - 1);
  const int y = std::clamp(static_cast<int>(std::lround(p.y())), 0, image.height - 1);
  return image.at(x, y);
}

// Light (quiet zone) minus dark (border) just outside and inside the edges' middles.
double EdgeContrast(const Image& gray, const std::array<Eigen::Vector2d, 4>& corners, double depth_px) {
  const Eigen::Vector2d centre = 0.25 * (corners[0] + corners[1] + corners[2] + corners[3]);
  double light = 0.0, dark = 0.0;
  int n = 0;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d a = corners[k], b = corners[(k + 1) % 4];
    Eigen::Vector2d normal(-(b - a).y(), (b - a).x());
    normal.normalize();
    if ((a - centre).dot(normal) < 0) normal = -normal;
    for (double s : {0.3, 0.5, 0.7}) {
      const Eigen::Vector2d p = a + s * (b - a);
      light += SampleGray(gray, p + depth_px * normal);
      dark += SampleGray(gray, p - depth_px * normal);
      ++n;
    }
  }
  return (light - dark) / n;
}

// Residuals (8) of the four corners and their Jacobian with respect to a left tangent
// perturbation [rho, phi] of camera_from_marker: exp([rho, phi]) moves a camera-frame point
// X by rho + phi x X to first order, so only the projection is differentiated (central
// differences in camera coordinates). False when a corner is not projectable.
bool CornerResiduals(const Camera& camera, const Rigid3d& camera_from_marker, double side_m,
                     const std::array<Eigen::Vector2d, 4>& corners_px, Eigen::Matrix<double, 8, 1>* residuals,
                     Eigen::Matrix<double, 8, 6>* jacobian) {
  const auto corners = CanonicalCorners(side_m);
  constexpr double kStep = 1e-6;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d point = camera_from_marker * corners[k];
    const auto p = camera.Project(point);
    if (!p) return false;
    residuals->segment<2>(2 * k) = *p - corners_px[k];
    Eigen::Matrix<double, 2, 3> d_projection;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d step = kStep * Eigen::Vector3d::Unit(i);
      const auto plus = camera.Project(point + step);
      const auto minus = camera.Project(point - step);
      if (!plus || !minus) return false;
      d_projection.col(i) = (*plus - *minus) / (2 * kStep);
    }
    Eigen::Matrix<double, 3, 6> d_point;
    d_point.leftCols<3>().setIdentity();
    d_point.rightCols<3>() << 0, point.z(), -point.y(), -point.z(), 0, point.x(), point.y(), -point.x(), 0;
    jacobian->block<2, 6>(2 * k, 0) = d_projection * d_point;
  }
  return true;
}

// Levenberg-Marquardt on the pixel reprojection error through the full camera model: IPPE
// works on a homography and is not exact (about 1 px on an off-centre 60 px square).
Rigid3d RefinePose(const Camera& camera, Rigid3d pose, double side_m, const std::array<Eigen::Vector2d, 4>& corners_px) {
  double lambda = 1e-3;
  Eigen::Matrix<double, 8, 1> r;
  Eigen::Matrix<double, 8, 6> j;
  if (!CornerResiduals(camera, pose, side_m, corners_px, &r, &j)) return pose;
  double cost = r.squaredNorm();
  for (int iteration = 0; iteration < 20 && cost > 1e-20; ++iteration) {
    Matrix6d h = j.transpose() * j;
    h.diagonal() *= 1.0 + lambda;
    const Vector6d step = -h.ldlt().solve(j.transpose() * r);
    const Rigid3d candidate = Rigid3d::Exp(step) * pose;
    Eigen::Matrix<double, 8, 1> r2;
    Eigen::Matrix<double, 8, 6> j2;
    if (CornerResiduals(camera, candidate, side_m, corners_px, &r2, &j2) && r2.squaredNorm() < cost) {
      pose = candidate;
      r = r2;
      j = j2;
      const double improvement = cost - r2.squaredNorm();
      cost = r2.squaredNorm();
      lambda *= 0.3;
      if (improvement < 1e-12 * (1.0 + cost)) break;
    } else {
      lambda *= 10.0;
      if (lambda > 1e8) break;
    }
  }
  return pose;
}

}  // namespace

Matrix6d MarkerPoseCovariance(const Camera& camera, const Rigid3d& camera_from_marker, double side_m,
                              double sigma_px) {
  Eigen::Matrix<double, 8, 1> residuals;
  Eigen::Matrix<double, 8, 6> jacobian;
  // Only the Jacobian matters: the corners passed are placeholders.
  const std::array<Eigen::Vector2d, 4> any = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(),
                                              Eigen::Vector2d::Zero()};
  if (!CornerResiduals(camera, camera_from_marker, side_m, any, &residuals, &jacobian))
    return Matrix6d::Identity() * 1e6;
  const Matrix6d information = jacobian.transpose() * jacobian / (sigma_px * sigma_px);
  return information.ldlt().solve(Matrix6d::Identity());
}

void MarkerBranchHistory::Apply(TimestampNs timestamp_ns, const Camera& camera, double corner_sigma_px,
                                AdmittedMarker* marker) {
  if (!marker->accepted) return;
  const int id = marker->detection.id;
  if (marker->ambiguity == MarkerAmbiguity::kResolved) {
    last_resolved_[id] = {timestamp_ns, marker->best()->camera_from_marker.rotation};
    return;
  }
  const auto it = last_resolved_.find(id);
  if (it == last_resolved_.end() || marker->hypotheses.size() < 2) return;
  if (NsToSeconds(timestamp_ns - it->second.timestamp_ns) > window_s_) return;
  std::vector<int> compatible;
  for (int i = 0; i < 2; ++i) {
    const double angle =
        RotationAngleBetween(marker->hypotheses[i].camera_from_marker.rotation, it->second.camera_from_marker) *
        kRadToDeg;
    if (angle <= max_angle_deg_) compatible.push_back(i);
  }
  if (compatible.size() != 1) return;
  if (compatible[0] == 1) std::swap(marker->hypotheses[0], marker->hypotheses[1]);
  marker->rms_px = marker->hypotheses[0].rms_px;
  marker->covariance =
      MarkerPoseCovariance(camera, marker->hypotheses[0].camera_from_marker, marker->side_m, corner_sigma_px);
  marker->ambiguity = MarkerAmbiguity::kResolved;
  marker->reason = "branch_from_history";
  // Not remembered: a branch picked from history must not extend the window by chaining.
}

const char* MarkerAmbiguityName(MarkerAmbiguity ambiguity) {
  switch (ambiguity) {
    case MarkerAmbiguity::kResolved:
      return "resolved";
    case MarkerAmbiguity::kUnresolved:
      return "unresolved";
    case MarkerAmbiguity::kAssistOnly:
      return "assist-only";
  }
  return "unknown";
}

double MarkerReprojectionRms(const Camera& camera, const Rigid3d& camera_from_marker, double side_m,
                             const std::array<Eigen::Vector2d, 4>& corners_px) {
  const auto corners = CanonicalCorners(side_m);
  double sum = 0.0;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d p = camera_from_marker * corners[k];
    const auto pixel = camera.Project(p);
    if (!pixel) return std::numeric_limits<double>::infinity();
    sum += (*pixel - corners_px[k]).squaredNorm();
  }
  return std::sqrt(sum / 4.0);
}

namespace {

// The marker's positive-depth pose hypotheses, best first, at most the two best minima.
std::vector<MarkerPoseHypothesis> PoseHypotheses(const Camera& camera, const std::vector<cv::Point2d>& normalised,
                                                 double side_m, const std::array<Eigen::Vector2d, 4>& c) {
  std::vector<MarkerPoseHypothesis> hypotheses;
  const auto object_corners = CanonicalCorners(side_m);
  std::vector<cv::Point3d> object;
  for (const auto& p : object_corners) object.emplace_back(p.x(), p.y(), p.z());
  // Candidates: both IPPE solutions, plus SQPnP, because IPPE degrades near fronto-parallel
  // views (it returned a 0.9 px fit and missed the exact one on an off-centre square). Each
  // is refined in pixels; duplicates are merged. OpenCV's iterative solver, a fourth
  // candidate once, changed none of 641 admissions over five scenarios and cost a fifth.
  std::vector<cv::Mat> rvecs, tvecs;
  try {
    cv::solvePnPGeneric(object, normalised, cv::Matx33d::eye(), cv::noArray(), rvecs, tvecs, false,
                        cv::SOLVEPNP_IPPE_SQUARE);
    cv::Mat rvec, tvec;
    if (cv::solvePnP(object, normalised, cv::Matx33d::eye(), cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_SQPNP)) {
      rvecs.push_back(rvec);
      tvecs.push_back(tvec);
    }
  } catch (const cv::Exception&) {
    // Degenerate corners: whatever candidates were found stay.
  }
  for (size_t i = 0; i < rvecs.size(); ++i) {
    cv::Matx33d r;
    cv::Rodrigues(rvecs[i], r);
    Eigen::Matrix3d rotation;
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 3; ++col) rotation(row, col) = r(row, col);
    const Eigen::Vector3d translation(tvecs[i].at<double>(0), tvecs[i].at<double>(1), tvecs[i].at<double>(2));
    MarkerPoseHypothesis h;
    h.camera_from_marker = RefinePose(camera, Rigid3d(Eigen::Quaterniond(rotation), translation), side_m, c);
    bool positive_depth = true;
    for (const auto& p : object_corners) positive_depth &= (h.camera_from_marker * p).z() > 0.0;
    if (!positive_depth) continue;
    h.rms_px = MarkerReprojectionRms(camera, h.camera_from_marker, side_m, c);
    const bool duplicate = std::any_of(hypotheses.begin(), hypotheses.end(), [&](const auto& other) {
      return RotationAngleBetween(other.camera_from_marker.rotation, h.camera_from_marker.rotation) < 0.5 / kRadToDeg &&
             (other.camera_from_marker.translation - h.camera_from_marker.translation).norm() < 1e-3;
    });
    if (!duplicate) hypotheses.push_back(h);
  }
  std::sort(hypotheses.begin(), hypotheses.end(),
            [](const auto& a, const auto& b) { return a.rms_px < b.rms_px; });
  if (hypotheses.size() > 2) hypotheses.resize(2);  // the two best local minima
  return hypotheses;
}

}  // namespace

AdmittedMarker AdmitMarker(const MarkerDetection& detection, double side_m, const Camera& camera, const Image& gray,
                           const AdmissionOptions& options) {
  AdmittedMarker result;
  result.detection = detection;
  result.side_m = side_m;
  const auto& c = detection.corners_px;
  result.min_side_px = 1e9;
  for (int k = 0; k < 4; ++k) result.min_side_px = std::min(result.min_side_px, (c[k] - c[(k + 1) % 4]).norm());
  // Shoelace area of the quadrilateral.
  double twice_area = 0.0;
  for (int k = 0; k < 4; ++k) twice_area += c[k].x() * c[(k + 1) % 4].y() - c[(k + 1) % 4].x() * c[k].y();
  result.area_px2 = std::abs(twice_area) / 2.0;

  auto reject = [&](const std::string& reason) {
    result.accepted = false;
    if (result.reason == "ok") result.reason = reason;
  };
  for (const auto& corner : c) {
    if (!camera.IsInImage(corner, options.border_margin_px)) {
      reject("border");
      break;
    }
  }
  if (result.min_side_px < options.min_side_px) reject("too_small");
  if (result.area_px2 < options.min_area_px2) reject("too_small");

  // IPPE on normalised (undistorted) coordinates, so every camera model is handled exactly.
  std::vector<cv::Point2d> normalised;
  for (const auto& corner : c) {
    const auto ray = camera.Unproject(corner);
    if (!ray || ray->z() <= 1e-9) {
      reject("not_unprojectable");
      return result;
    }
    normalised.emplace_back(ray->x() / ray->z(), ray->y() / ray->z());
  }
  result.hypotheses = PoseHypotheses(camera, normalised, side_m, c);
  if (result.hypotheses.empty()) {
    reject("no_pose");
    return result;
  }
  const MarkerPoseHypothesis& best = result.hypotheses[0];
  result.rms_px = best.rms_px;

  const Eigen::Vector3d normal = best.camera_from_marker.rotation * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d to_marker = best.camera_from_marker.translation.normalized();
  result.incidence_deg = std::acos(std::clamp(-normal.dot(to_marker), -1.0, 1.0)) * kRadToDeg;
  result.contrast = EdgeContrast(gray, c, std::clamp(result.min_side_px / (2.0 * options.cells), 1.0, 3.0));
  result.covariance = MarkerPoseCovariance(camera, best.camera_from_marker, side_m, options.corner_sigma_px);

  if (result.rms_px > options.max_corner_rms_px) reject("corner_rms");
  if (result.incidence_deg > options.max_incidence_deg) reject("incidence");
  if (result.contrast < options.min_contrast) reject("contrast");
  if (result.reason == "ok") result.accepted = true;

  // The ambiguity rule: a second positive-depth solution that differs materially while
  // fitting the corners almost as well leaves the pose unresolved.
  result.ambiguity = MarkerAmbiguity::kResolved;
  if (result.hypotheses.size() >= 2) {
    const MarkerPoseHypothesis& other = result.hypotheses[1];
    const double angle_deg =
        RotationAngleBetween(best.camera_from_marker.rotation, other.camera_from_marker.rotation) * kRadToDeg;
    const double centre_m = (best.camera_from_marker.Inverse().translation -
                             other.camera_from_marker.Inverse().translation).norm();
    const bool differ = angle_deg > options.ambiguity_angle_deg || centre_m > options.ambiguity_centre_m;
    if (differ && other.rms_px - best.rms_px < options.ambiguity_rms_px) {
      result.ambiguity = MarkerAmbiguity::kUnresolved;
      if (result.accepted) result.reason = "ippe_ambiguous";
    }
  }
  // One minimum in a flat valley is no better than two: when the corner noise alone leaves
  // the orientation uncertain by more than the ambiguity angle (2 sigma), the pose cannot
  // stand alone either.
  if (result.ambiguity == MarkerAmbiguity::kResolved) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> rotation_covariance(result.covariance.block<3, 3>(3, 3));
    const double sigma_deg = std::sqrt(std::max(0.0, rotation_covariance.eigenvalues().maxCoeff())) * kRadToDeg;
    if (2.0 * sigma_deg > options.ambiguity_angle_deg) {
      result.ambiguity = MarkerAmbiguity::kUnresolved;
      if (result.accepted) result.reason = "tilt_uncertain";
    }
  }
  if (!result.accepted) result.ambiguity = MarkerAmbiguity::kAssistOnly;
  return result;
}

}  // namespace monotag
