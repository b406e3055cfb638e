#include "slam/two_view_initializer.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>

#include "monotag/backend/point_bundle_adjustment.h"
#include "monotag/core/angles.h"
#include "monotag/core/errors.h"

namespace monotag {
namespace {


Rigid3d FromCv(const cv::Mat& r, const cv::Mat& t) {
  Eigen::Matrix3d rotation;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) rotation(i, j) = r.at<double>(i, j);
  Eigen::Vector3d translation(t.at<double>(0), t.at<double>(1), t.at<double>(2));
  if (translation.norm() > 0) translation.normalize();
  return Rigid3d(Eigen::Quaterniond(rotation), translation);
}

// Linear triangulation from two bearings (midpoint of the closest approach), in frame 1.
bool Triangulate(const Eigen::Vector3d& b1, const Eigen::Vector3d& b2, const Rigid3d& second_from_first,
                 Eigen::Vector3d* point) {
  // Ray 1: s * b1; ray 2 in frame 1: c2 + u * R^T b2, c2 = -R^T t.
  const Eigen::Matrix3d rt = second_from_first.rotation.conjugate().toRotationMatrix();
  const Eigen::Vector3d c2 = -(rt * second_from_first.translation);
  const Eigen::Vector3d d2 = rt * b2;
  Eigen::Matrix2d a;
  a << b1.dot(b1), -b1.dot(d2), b1.dot(d2), -d2.dot(d2);
  const Eigen::Vector2d rhs(b1.dot(c2), d2.dot(c2));
  if (std::abs(a.determinant()) < 1e-12) return false;
  const Eigen::Vector2d su = a.inverse() * rhs;
  *point = 0.5 * (su(0) * b1 + c2 + su(1) * d2);
  return su(0) > 0 && su(1) > 0;
}

struct Reconstruction {
  Rigid3d second_from_first;
  std::vector<Eigen::Vector3d> points;
  std::vector<bool> good;
  int num_good = 0;
  double parallax_deg = 0.0;
};

Reconstruction Reconstruct(const Camera& camera, const Rigid3d& second_from_first,
                           const std::vector<Eigen::Vector3d>& b1, const std::vector<Eigen::Vector3d>& b2,
                           const std::vector<Eigen::Vector2d>& p1, const std::vector<Eigen::Vector2d>& p2,
                           const std::vector<uchar>& inlier, const TwoViewOptions& options) {
  Reconstruction r;
  r.second_from_first = second_from_first;
  r.points.assign(b1.size(), Eigen::Vector3d::Zero());
  r.good.assign(b1.size(), false);
  const Eigen::Vector3d c2 = second_from_first.Inverse().translation;
  std::vector<double> parallaxes;
  for (size_t i = 0; i < b1.size(); ++i) {
    if (!inlier[i]) continue;
    Eigen::Vector3d x;
    if (!Triangulate(b1[i], b2[i], second_from_first, &x)) continue;
    const Eigen::Vector3d x2 = second_from_first * x;
    if (x.z() <= 0 || x2.z() <= 0) continue;
    const auto q1 = camera.Project(x), q2 = camera.Project(x2);
    if (!q1 || !q2) continue;
    if ((*q1 - p1[i]).norm() > options.max_reprojection_px || (*q2 - p2[i]).norm() > options.max_reprojection_px) continue;
    const double parallax = std::acos(std::clamp(x.normalized().dot((x - c2).normalized()), -1.0, 1.0)) * kRadToDeg;
    r.points[i] = x;
    r.good[i] = true;
    ++r.num_good;
    parallaxes.push_back(parallax);
  }
  if (!parallaxes.empty()) {
    std::sort(parallaxes.rbegin(), parallaxes.rend());
    r.parallax_deg = parallaxes[std::min<size_t>(parallaxes.size() - 1, options.min_points - 1)];
  }
  return r;
}

}  // namespace

TwoViewResult InitializeTwoView(const Camera& camera, const std::vector<Eigen::Vector2d>& first,
                                const std::vector<Eigen::Vector2d>& second, const TwoViewOptions& options) {
  MONOTAG_CHECK(first.size() == second.size(), "two-view initialisation needs matched pairs");
  TwoViewResult result;
  std::vector<Eigen::Vector3d> b1, b2;
  std::vector<Eigen::Vector2d> p1, p2;
  std::vector<cv::Point2d> n1, n2;
  std::vector<int> source;
  for (size_t i = 0; i < first.size(); ++i) {
    const auto r1 = camera.Unproject(first[i]), r2 = camera.Unproject(second[i]);
    // Normalised coordinates need rays in front of the camera; wide fisheye rays beyond
    // ~78 degrees are left out of the initialisation.
    if (!r1 || !r2 || r1->z() < 0.2 || r2->z() < 0.2) continue;
    b1.push_back(*r1);
    b2.push_back(*r2);
    p1.push_back(first[i]);
    p2.push_back(second[i]);
    n1.emplace_back(r1->x() / r1->z(), r1->y() / r1->z());
    n2.emplace_back(r2->x() / r2->z(), r2->y() / r2->z());
    source.push_back(static_cast<int>(i));
  }
  result.points.assign(first.size(), Eigen::Vector3d::Zero());
  result.triangulated.assign(first.size(), false);
  if (static_cast<int>(n1.size()) < options.min_points) {
    result.reason = "too_few_matches";
    return result;
  }
  const double threshold = options.ransac_threshold_px / (0.5 * (camera.fx() + camera.fy()));
  std::vector<uchar> e_mask, h_mask;
  cv::Mat e = cv::findEssentialMat(n1, n2, 1.0, cv::Point2d(0, 0), cv::RANSAC, 0.999, threshold, e_mask);
  cv::Mat h = cv::findHomography(n1, n2, cv::RANSAC, threshold, h_mask, 2000, 0.999);
  const int e_support = e.rows == 3 ? static_cast<int>(std::count(e_mask.begin(), e_mask.end(), 1)) : 0;
  const int h_support = h.empty() ? 0 : static_cast<int>(std::count(h_mask.begin(), h_mask.end(), 1));
  if (e_support + h_support == 0) {
    result.reason = "no_model";
    return result;
  }
  const bool use_homography = static_cast<double>(h_support) / (h_support + e_support) > options.homography_ratio;

  std::vector<Reconstruction> candidates;
  if (use_homography) {
    result.model = "homography";
    std::vector<cv::Mat> rotations, translations, normals;
    cv::decomposeHomographyMat(h, cv::Matx33d::eye(), rotations, translations, normals);
    for (size_t i = 0; i < rotations.size(); ++i)
      candidates.push_back(Reconstruct(camera, FromCv(rotations[i], translations[i]), b1, b2, p1, p2, h_mask, options));
  } else {
    result.model = "essential";
    cv::Mat r1, r2, t;
    cv::decomposeEssentialMat(e.rowRange(0, 3), r1, r2, t);
    for (const cv::Mat& r : {r1, r2})
      for (double sign : {1.0, -1.0})
        candidates.push_back(Reconstruct(camera, FromCv(r, sign * t), b1, b2, p1, p2, e_mask, options));
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const Reconstruction& a, const Reconstruction& b) { return a.num_good > b.num_good; });
  const Reconstruction& best = candidates.front();
  result.num_points = best.num_good;
  result.parallax_deg = best.parallax_deg;
  if (best.num_good < options.min_points) {
    result.reason = "too_few_points";
    return result;
  }
  if (best.parallax_deg < options.min_parallax_deg) {
    result.reason = "low_parallax";
    return result;
  }
  // A second solution nearly as well supported leaves the motion ambiguous.
  if (candidates.size() > 1 && candidates[1].num_good > 0.75 * best.num_good) {
    result.reason = "ambiguous_motion";
    return result;
  }
  // Two-view bundle adjustment in pixels through the camera model (the linear estimate works
  // on normalised coordinates, whose noise grows towards a wide lens's periphery), then the
  // gauge: first camera at the origin, |t| = 1.
  std::vector<Rigid3d> cameras = {Rigid3d(), best.second_from_first};
  std::vector<Eigen::Vector3d> points;
  std::vector<PointObservation> observations;
  std::vector<int> point_of;
  for (size_t i = 0; i < source.size(); ++i) {
    if (!best.good[i]) continue;
    const int index = static_cast<int>(points.size());
    points.push_back(best.points[i]);
    point_of.push_back(static_cast<int>(i));
    observations.push_back({0, index, p1[i], 1.0});
    observations.push_back({1, index, p2[i], 1.0});
  }
  const PointBundleSummary refined = SolvePointBundle(camera, &cameras, &points, {true, false},
                                                      std::vector<bool>(points.size(), false), observations, {});
  const double scale = cameras[1].translation.norm();
  if (!refined.usable || !(scale > 1e-9)) {
    result.reason = "refinement_failed";
    return result;
  }
  result.success = true;
  result.reason = "ok";
  result.second_from_first = Rigid3d(cameras[1].rotation, cameras[1].translation / scale);
  for (size_t k = 0; k < points.size(); ++k) {
    result.points[source[point_of[k]]] = points[k] / scale;
    result.triangulated[source[point_of[k]]] = true;
  }
  return result;
}

}  // namespace monotag
