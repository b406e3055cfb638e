#include "marker_side_fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace monotag {
namespace {

constexpr double kMinSpreadOverNoise = 4.0;  // camera-centre spread / residual, both RMS over views

// The offsets carry the single-view noise (mostly along depth), so they are the regressand:
// with w = declared / true side and Y = w * centre, each view gives d_i = Y - w c_i, three
// rows [I, -c_i] [Y; w] = d_i, linear in (Y, w). (Regressing on the noisy offsets instead
// would pull the ratio towards 0.)
struct LinearFit {
  bool solved = false;
  Eigen::Vector3d y = Eigen::Vector3d::Zero();
  double w = 1.0, w_variance = std::numeric_limits<double>::infinity();
  double residual_squared = 0.0, centre_spread_squared = 0.0;
};

double Residual(const LinearFit& fit, const MarkerSideView& v) {
  return (fit.y - fit.w * v.camera_centre - v.centre_offset).norm();
}

LinearFit Solve(const std::vector<const MarkerSideView*>& views) {
  LinearFit fit;
  if (views.size() < 2) return fit;
  Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
  Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
  Eigen::Vector3d mean_centre = Eigen::Vector3d::Zero();
  for (const MarkerSideView* v : views) {
    normal.topLeftCorner<3, 3>() += Eigen::Matrix3d::Identity();
    normal.topRightCorner<3, 1>() -= v->camera_centre;
    normal(3, 3) += v->camera_centre.squaredNorm();
    rhs.head<3>() += v->centre_offset;
    rhs(3) -= v->camera_centre.dot(v->centre_offset);
    mean_centre += v->camera_centre / static_cast<double>(views.size());
  }
  normal.bottomLeftCorner<1, 3>() = normal.topRightCorner<3, 1>().transpose();
  const Eigen::FullPivLU<Eigen::Matrix4d> lu(normal);
  if (!lu.isInvertible()) return fit;
  const Eigen::Vector4d x = lu.solve(rhs);
  fit.solved = true;
  fit.y = x.head<3>();
  fit.w = x(3);
  for (const MarkerSideView* v : views) {
    fit.residual_squared += std::pow(Residual(fit, *v), 2);
    fit.centre_spread_squared += (v->camera_centre - mean_centre).squaredNorm();
  }
  fit.w_variance = fit.residual_squared / (3.0 * views.size() - 4.0) * lu.inverse()(3, 3);
  return fit;
}

}  // namespace

MarkerSideFit FitMarkerSide(const std::vector<MarkerSideView>& views) {
  std::vector<const MarkerSideView*> used;
  for (const MarkerSideView& v : views) used.push_back(&v);
  LinearFit fit = Solve(used);
  if (fit.solved && used.size() >= 4) {
    // One trimming round: a wrong IPPE branch or a mis-tracked frame is one view far off.
    std::vector<double> residuals;
    for (const MarkerSideView* v : used) residuals.push_back(Residual(fit, *v));
    std::vector<double> sorted = residuals;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double limit = 3.0 * std::max(sorted[sorted.size() / 2], 1e-6);
    std::vector<const MarkerSideView*> kept;
    for (size_t i = 0; i < used.size(); ++i)
      if (residuals[i] <= limit) kept.push_back(used[i]);
    if (kept.size() < used.size()) {
      used = kept;
      fit = Solve(used);
    }
  }
  MarkerSideFit out;
  out.views = static_cast<int>(used.size());
  out.ratio_sigma = std::numeric_limits<double>::infinity();
  if (!fit.solved || !(std::abs(fit.w) > 1e-9)) return out;
  out.ratio = 1.0 / fit.w;
  out.centre = fit.y / fit.w;
  // Camera centres that barely move against the residuals measure nothing.
  const bool observable = fit.centre_spread_squared >= kMinSpreadOverNoise * kMinSpreadOverNoise * fit.residual_squared;
  if (observable && std::isfinite(fit.w_variance) && fit.w_variance >= 0.0)
    out.ratio_sigma = std::sqrt(fit.w_variance) / (fit.w * fit.w);  // d(1/w) = dw / w^2
  return out;
}

bool SideContradicted(const MarkerSideFit& fit, double tolerance) {
  if (!std::isfinite(fit.ratio_sigma) || fit.views < 2) return false;
  const double off = std::abs(fit.ratio - 1.0);
  return off > tolerance && off > 5.0 * fit.ratio_sigma;
}

}  // namespace monotag
