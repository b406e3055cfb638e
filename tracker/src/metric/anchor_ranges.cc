#include "metric/anchor_ranges.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

namespace monotag {
namespace {

double MeanSidePx(const KeyFrameMarker& m) {
  double sum = 0.0;
  for (int k = 0; k < 4; ++k) sum += (m.corners_px[k] - m.corners_px[(k + 1) % 4]).norm();
  return sum / 4.0;
}

struct Solution {
  bool ok = false;
  Eigen::Vector4d x = Eigen::Vector4d::Zero();  // X, k
  Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
  std::vector<double> chi2;                     // per view
};

// The information of one view's residual X - c - k v, in map units at `k` map units per metre.
Eigen::Matrix3d Information(const AnchorRangeView& v, double k) {
  const Eigen::Vector3d u = v.to_marker_world.normalized();
  const Eigen::Matrix3d along = u * u.transpose();
  const Eigen::Matrix3d across = Eigen::Matrix3d::Identity() - along;
  return (along / (v.range_sigma_m * v.range_sigma_m) + across / (v.lateral_sigma_m * v.lateral_sigma_m)) / (k * k);
}

Solution Solve(const std::vector<AnchorRangeView>& views, const std::vector<bool>& used, double k) {
  Solution s;
  Eigen::Vector4d gradient = Eigen::Vector4d::Zero();
  for (size_t i = 0; i < views.size(); ++i) {
    if (!used[i]) continue;
    Eigen::Matrix<double, 3, 4> a;
    a.leftCols<3>() = Eigen::Matrix3d::Identity();
    a.col(3) = -views[i].to_marker_world;
    const Eigen::Matrix3d w = Information(views[i], k);
    s.normal += a.transpose() * w * a;
    gradient += a.transpose() * w * views[i].centre_map;
  }
  const Eigen::LDLT<Eigen::Matrix4d> ldlt(s.normal);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0)) return s;
  s.x = ldlt.solve(gradient);
  if (!(s.x(3) > 0)) return s;
  for (const AnchorRangeView& v : views) {
    const Eigen::Vector3d r = s.x.head<3>() - v.centre_map - s.x(3) * v.to_marker_world;
    s.chi2.push_back(r.dot(Information(v, s.x(3)) * r));
  }
  s.ok = true;
  return s;
}

}  // namespace

std::map<int, std::vector<AnchorRangeView>> AnchorRangeViews(const Map& map, double min_corner_sigma_px) {
  std::map<int, std::vector<AnchorRangeView>> views;
  for (const auto& [id, kf] : map.keyframes()) {
    const Rigid3d world_from_camera = kf.camera_from_world.Inverse();
    for (const KeyFrameMarker& m : kf.markers) {
      if (m.weight < 1.0 || m.camera_from_marker.empty()) continue;
      Eigen::Vector3d position = Eigen::Vector3d::Zero();
      const size_t flips = m.resolved ? 1 : m.camera_from_marker.size();
      for (size_t h = 0; h < flips; ++h) position += m.camera_from_marker[h].translation / static_cast<double>(flips);
      double spread = 0.0;
      for (size_t h = 0; h < flips; ++h)
        spread = std::max(spread, (m.camera_from_marker[h].translation - position).norm());
      const double side_px = MeanSidePx(m);
      if (!(side_px > 0)) continue;
      const double corner_sigma_px = std::max(min_corner_sigma_px, m.rms_px);
      AnchorRangeView v;
      v.keyframe = id;
      v.centre_map = world_from_camera.translation;
      v.to_marker_world = world_from_camera.rotation * position;
      // The range comes from the apparent size, the bearing from the image position.
      const double range_noise = position.norm() * corner_sigma_px / side_px;
      v.range_sigma_m = std::sqrt(range_noise * range_noise + spread * spread);
      v.lateral_sigma_m = m.side_m * corner_sigma_px / side_px;
      views[m.id].push_back(v);
    }
  }
  return views;
}

RangeScaleFit FitRangeScale(const std::vector<AnchorRangeView>& views) {
  RangeScaleFit fit;
  if (views.size() < 2) return fit;
  constexpr double kChi2Dof3 = 11.345;  // 99 %
  std::vector<bool> used(views.size(), true);
  // Weights depend on k: a first solve at 1, then each at the last k. One gross outlier
  // pulls every residual up, so views go one at a time, the worst first, while it is
  // beyond the gate (at most half of them).
  Solution s = Solve(views, used, 1.0);
  if (!s.ok) return fit;
  for (size_t dropped = 0;; ++dropped) {
    s = Solve(views, used, s.x(3));
    if (!s.ok) return fit;
    int worst = -1;
    for (size_t i = 0; i < views.size(); ++i)
      if (used[i] && s.chi2[i] > kChi2Dof3 && (worst < 0 || s.chi2[i] > s.chi2[worst])) worst = static_cast<int>(i);
    if (worst < 0 || 2 * (dropped + 1) > views.size()) break;
    used[worst] = false;
  }
  const int kept = static_cast<int>(std::count(used.begin(), used.end(), true));
  double chi2 = 0.0;
  for (size_t i = 0; i < views.size(); ++i)
    if (used[i]) chi2 += s.chi2[i];
  const int dof = 3 * kept - 4;
  const double inflation = dof > 0 ? std::max(1.0, chi2 / dof) : 1.0;
  const double k = s.x(3);
  const double k_sigma = std::sqrt(s.normal.inverse()(3, 3) * inflation);
  fit.usable = std::isfinite(k_sigma);
  fit.scale = 1.0 / k;
  fit.sigma = k_sigma / (k * k);
  fit.views = kept;
  for (size_t i = 0; i < views.size(); ++i)
    for (size_t j = i + 1; j < views.size(); ++j)
      if (used[i] && used[j])
        fit.travel_m = std::max(fit.travel_m, (views[i].to_marker_world - views[j].to_marker_world).norm());
  return fit;
}

}  // namespace monotag
