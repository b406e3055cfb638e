#include "slam/pose_support.h"

#include <algorithm>
#include <cmath>

namespace monotag {

SupportOptions TrackerSupportOptions(const MonocularTrackerOptions& options) {
  SupportOptions support;
  support.full_orb_support = options.keyframe_min_inliers;
  support.orb_chi2_gate = options.tracking.chi2_threshold;
  support.marker_gate_px = options.metric.max_marker_rms_px;
  return support;
}

void SupportMeter::AddPoints(const Camera& camera, const Map& map, const std::vector<OrbKeypoint>& keypoints,
                             const std::vector<std::pair<int, MapPointId>>& matches, const Rigid3d& camera_from_world,
                             double scale_factor) {
  for (const auto& [index, point] : matches) {
    const MapPoint* found = map.FindMapPoint(point);
    if (!found) continue;
    const auto pixel = camera.Project(camera_from_world * found->position_world);
    if (!pixel) continue;
    const OrbKeypoint& k = keypoints[index];
    const double sq = (*pixel - k.pixel).squaredNorm();
    const double sigma = std::pow(scale_factor, k.octave);
    ++points_;
    point_sq_px_ += sq;
    point_sq_sigma_ += sq / (sigma * sigma);
  }
}

void SupportMeter::AddAnchors(int used, int visible, double rms_px) {
  anchors_used_ += used;
  anchors_visible_ += std::max(used, visible);
  anchor_sq_px_ += 4.0 * used * rms_px * rms_px;
}

PoseSupport SupportMeter::Result(const SupportOptions& options) const {
  PoseSupport support;
  const int observations = points_ + 4 * anchors_used_;
  if (observations == 0) return support;
  support.rms_px = std::sqrt((point_sq_px_ + anchor_sq_px_) / observations);
  double orb = 0.0, anchors = 0.0;
  if (points_ > 0) {
    // The RMS residual length in sigmas against the gate's radius (chi-square of 2 dof).
    const double rms_sigma = std::sqrt(point_sq_sigma_ / points_);
    orb = std::min(1.0, static_cast<double>(points_) / options.full_orb_support) *
          std::max(0.0, 1.0 - rms_sigma / std::sqrt(options.orb_chi2_gate));
  }
  if (anchors_used_ > 0) {
    const double rms = std::sqrt(anchor_sq_px_ / (4.0 * anchors_used_));
    anchors = static_cast<double>(anchors_used_) / anchors_visible_ * std::max(0.0, 1.0 - rms / options.marker_gate_px);
  }
  support.confidence = std::max(orb, anchors);
  return support;
}

}  // namespace monotag
