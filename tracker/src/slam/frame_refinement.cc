#include "slam/frame_refinement.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "monotag/backend/joint_bundle_adjustment.h"
#include "monotag/tracker/monocular_tracker.h"
#include "slam/pose_support.h"

namespace monotag {

FrameEvidence CaptureFrameEvidence(MapId map, const OrbFeatures& features,
                                   const std::vector<std::pair<int, MapPointId>>& inlier_matches,
                                   const std::vector<KeyFrameMarker>& markers, const std::vector<int>& anchor_ids,
                                   int anchors_visible) {
  FrameEvidence evidence;
  evidence.map = map;
  evidence.anchors_visible = anchors_visible;
  evidence.points.reserve(inlier_matches.size());
  for (size_t i = 0; i < inlier_matches.size(); ++i) {
    const OrbKeypoint& k = features.keypoints[inlier_matches[i].first];
    const MapPointId::ValueType point = inlier_matches[i].second.value();
    if (point > std::numeric_limits<int32_t>::max()) continue;
    evidence.points.push_back({k.pixel.cast<float>(), static_cast<int32_t>(point), static_cast<int16_t>(k.octave)});
  }
  for (const KeyFrameMarker& m : markers)
    if (std::find(anchor_ids.begin(), anchor_ids.end(), m.id) != anchor_ids.end()) {
      evidence.anchors.push_back(m);
      evidence.anchors.back().camera_from_marker.clear();  // only the corners are evidence here
    }
  return evidence;
}

void RenameAbsorbedEvidence(MapId absorbed, MapId survivor, const Map::AbsorbedIds& ids, FrameEvidence* evidence) {
  if (evidence->map != absorbed) return;
  evidence->map = survivor;
  for (FramePointEvidence& p : evidence->points) {
    const auto it = ids.points.find(MapPointId(p.point));
    p.point = it == ids.points.end() || it->second.value() > std::numeric_limits<int32_t>::max()
                  ? -1
                  : static_cast<int32_t>(it->second.value());
  }
}

FramePoseSolve SolveFrameAgainstMap(const Camera& camera, const Map& map, const FrameEvidence& evidence,
                                    const Rigid3d& start, const MetricOptions& metric, double scale_factor,
                                    double chi2_threshold, int min_inliers) {
  FramePoseSolve result;
  result.camera_from_world = start;
  std::vector<const MapPoint*> found(evidence.points.size(), nullptr);
  std::vector<bool> inlier(evidence.points.size(), false);
  for (size_t i = 0; i < evidence.points.size(); ++i) {
    found[i] = map.FindMapPoint(MapPointId(evidence.points[i].point));
    inlier[i] = found[i] != nullptr;
  }
  JointBundleOptions joint;
  joint.points.max_iterations = 10;
  joint.markers.sigma_px = metric.marker_sigma_px;
  joint.markers.huber_px = metric.marker_huber_px;
  Rigid3d pose = start;
  for (int round = 0; round < 2; ++round) {
    JointBundleProblem problem;
    problem.camera_from_world = {pose};
    problem.camera_fixed = {false};
    std::vector<size_t> evidence_of;  // problem observation -> evidence point
    for (size_t i = 0; i < evidence.points.size(); ++i) {
      if (!inlier[i]) continue;
      const FramePointEvidence& e = evidence.points[i];
      problem.point_observations.push_back(
          {0, static_cast<int>(problem.points.size()), e.pixel.cast<double>(), std::pow(scale_factor, e.octave)});
      problem.points.push_back(found[i]->position_world);
      evidence_of.push_back(i);
    }
    problem.point_fixed.assign(problem.points.size(), true);
    for (const KeyFrameMarker& m : evidence.anchors) {
      const auto it = map.markers().find(m.id);
      if (it == map.markers().end() || !it->second.registered) return result;  // the anchor is gone
      MarkerCornerObservation o;
      o.camera = 0;
      o.marker = static_cast<int>(problem.world_from_marker.size());
      o.corners_px = m.corners_px;
      o.weight = m.weight;
      problem.marker_observations.push_back(o);
      problem.world_from_marker.push_back(it->second.world_from_marker);
      problem.side_m.push_back(it->second.side_m);
      problem.marker_fixed.push_back(true);
    }
    if (static_cast<int>(problem.point_observations.size()) < min_inliers) return result;
    const JointBundleSummary summary = SolveJointBundle(camera, &problem, joint);
    if (!summary.usable) return result;
    pose = problem.camera_from_world[0];
    int kept = 0;
    for (size_t j = 0; j < evidence_of.size(); ++j) {
      inlier[evidence_of[j]] = summary.point_chi2[j] <= chi2_threshold;
      kept += inlier[evidence_of[j]];
    }
    if (kept < min_inliers) return result;
    if (round == 1) {
      double sum = 0.0;
      for (size_t j = 0; j < problem.marker_observations.size(); ++j) {
        if (!(summary.marker_rms_px[j] <= metric.max_marker_rms_px)) return result;
        sum += summary.marker_rms_px[j] * summary.marker_rms_px[j];
      }
      if (!problem.marker_observations.empty())
        result.marker_rms_px = std::sqrt(sum / static_cast<double>(problem.marker_observations.size()));
    }
  }
  for (size_t i = 0; i < evidence.points.size(); ++i) {
    OrbKeypoint k;
    k.pixel = evidence.points[i].pixel.cast<double>();
    k.octave = evidence.points[i].octave;
    result.keypoints.push_back(k);
    if (inlier[i]) result.inliers.push_back({static_cast<int>(i), MapPointId(evidence.points[i].point)});
  }
  result.ok = true;
  result.camera_from_world = pose;
  return result;
}

void MonocularTracker::KeepFrameEvidence(size_t record_index, FrameEvidence evidence) {
  frame_evidence_points_ += evidence.points.size();
  frame_evidence_[record_index] = std::move(evidence);
  // Bounded memory on long runs: the oldest frames are solved against the map as it is now
  // (their points long adjusted) and let go.
  while (frame_evidence_points_ > static_cast<size_t>(options_.refine_frames_held_points) && !frame_evidence_.empty()) {
    const auto oldest = frame_evidence_.begin();
    if (oldest->first < frames_.size()) RefineTrackedFrame(oldest->first, oldest->second);
    frame_evidence_points_ -= oldest->second.points.size();
    frame_evidence_.erase(oldest);
  }
}

void MonocularTracker::RefineTrackedFrames() {
  for (const auto& [index, evidence] : frame_evidence_)
    if (index < frames_.size()) RefineTrackedFrame(index, evidence);
  frame_evidence_.clear();
  frame_evidence_points_ = 0;
}

void MonocularTracker::RefineTrackedFrame(size_t record_index, const FrameEvidence& evidence) {
  TrackedFrame& record = frames_[record_index];
  if (record.map < 0 || record.recovered) return;
  Map& map = *atlas_.maps()[record.map];
  if (map.id() != evidence.map) return;  // re-posed in another map by a recovery pass
  const FrameAnchor* anchor = map.FindFrameAnchor(FrameId(record.frame));
  if (!anchor || !map.HasKeyFrame(anchor->reference)) return;
  const Rigid3d reference_from_world = map.keyframe(anchor->reference).camera_from_world;
  const FramePoseSolve solve =
      SolveFrameAgainstMap(camera_, map, evidence, anchor->camera_from_reference * reference_from_world,
                           options_.metric, options_.orb.scale_factor, options_.tracking.chi2_threshold,
                           options_.tracking.min_inliers);
  if (!solve.ok) return;
  map.SetFrameAnchor(FrameId(record.frame), {anchor->reference, solve.camera_from_world * reference_from_world.Inverse()});
  record.inliers = static_cast<int>(solve.inliers.size());
  record.marker_rms_px = solve.marker_rms_px;
  SupportMeter meter;
  meter.AddPoints(camera_, map, solve.keypoints, solve.inliers, solve.camera_from_world, options_.orb.scale_factor);
  if (!record.marker_ids.empty())
    meter.AddAnchors(static_cast<int>(record.marker_ids.size()), evidence.anchors_visible, record.marker_rms_px);
  const PoseSupport support = meter.Result(TrackerSupportOptions(options_));
  record.rms_px = support.rms_px;
  record.confidence = support.confidence;
}

}  // namespace monotag
