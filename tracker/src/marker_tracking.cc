#include "monotag/tracker/marker_tracking.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <set>

#include "monotag/backend/joint_bundle_adjustment.h"
#include "monotag/backend/pose_graph.h"
#include "monotag/tracker/map_correction.h"

namespace monotag {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

double AngleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) { return a.angularDistance(b) * kRadToDeg; }

MarkerCornerObservation CornerObservation(const KeyFrameMarker& m, int camera, int marker) {
  MarkerCornerObservation o;
  o.camera = camera;
  o.marker = marker;
  o.corners_px = m.corners_px;
  o.weight = m.weight;
  return o;
}

// Registered anchors of `map` among `markers`, as fixed blocks of a joint problem.
void AddFixedAnchors(const Map& map, const std::vector<KeyFrameMarker>& markers, const std::vector<int>& excluded,
                     JointBundleProblem* problem, std::vector<int>* ids) {
  for (const KeyFrameMarker& m : markers) {
    const auto it = map.markers().find(m.id);
    if (it == map.markers().end() || !it->second.registered) continue;
    if (std::find(excluded.begin(), excluded.end(), m.id) != excluded.end()) continue;
    problem->marker_observations.push_back(CornerObservation(m, 0, static_cast<int>(problem->world_from_marker.size())));
    problem->world_from_marker.push_back(it->second.world_from_marker);
    problem->side_m.push_back(it->second.side_m);
    problem->marker_fixed.push_back(true);
    ids->push_back(m.id);
  }
}

JointBundleOptions JointOptions(const MetricOptions& options, int iterations) {
  JointBundleOptions joint;
  joint.points.max_iterations = iterations;
  joint.markers.sigma_px = options.marker_sigma_px;
  joint.markers.huber_px = options.marker_huber_px;
  return joint;
}

// RMS over the full-weight observations of a solved problem, and the worst of them.
std::pair<double, double> FullWeightRms(const JointBundleProblem& problem, const JointBundleSummary& summary) {
  double sum = 0.0, worst = 0.0;
  int n = 0;
  for (size_t i = 0; i < problem.marker_observations.size(); ++i) {
    if (problem.marker_observations[i].weight < 1.0) continue;
    const double rms = summary.marker_rms_px[i];
    if (!std::isfinite(rms)) return {std::numeric_limits<double>::infinity(), rms};
    sum += rms * rms;
    worst = std::max(worst, rms);
    ++n;
  }
  return {n ? std::sqrt(sum / n) : std::numeric_limits<double>::infinity(), worst};
}

// One keyframe's view of an anchor: its centre in the map and in the anchor's frame.
struct Correspondence {
  Eigen::Vector3d centre_map, centre_marker;
  Eigen::Quaterniond map_from_camera, marker_from_camera;
  KeyFrameId keyframe;
};

// The similarity marker_from_map: rotation from the camera orientations (a short, nearly
// straight path leaves the centres alone blind to rotations about it), then scale and
// translation from the centres.
std::optional<Sim3d> FitSimilarity(const std::vector<Correspondence>& list) {
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  for (const Correspondence& c : list) {
    Eigen::Quaterniond q = c.marker_from_camera * c.map_from_camera.conjugate();
    if (sum.dot(q.coeffs()) < 0) q.coeffs() *= -1.0;
    sum += q.coeffs();
  }
  const Eigen::Quaterniond rotation = Eigen::Quaterniond(sum).normalized();
  Eigen::Vector3d mean_map = Eigen::Vector3d::Zero(), mean_marker = Eigen::Vector3d::Zero();
  for (const Correspondence& c : list) {
    mean_map += c.centre_map / static_cast<double>(list.size());
    mean_marker += c.centre_marker / static_cast<double>(list.size());
  }
  double numerator = 0.0, denominator = 0.0;
  for (const Correspondence& c : list) {
    const Eigen::Vector3d rotated = rotation * (c.centre_map - mean_map);
    numerator += rotated.dot(c.centre_marker - mean_marker);
    denominator += rotated.squaredNorm();
  }
  if (!(denominator > 0) || !(numerator > 0)) return std::nullopt;
  const double scale = numerator / denominator;
  return Sim3d(scale, rotation, mean_marker - scale * (rotation * mean_map));
}

// Resolved full-weight observations of each marker, one per keyframe.
std::map<int, std::vector<Correspondence>> AnchorViews(const Map& map, int* observations, int* keyframes) {
  std::map<int, std::vector<Correspondence>> views;
  for (const auto& [id, kf] : map.keyframes()) {
    bool any = false;
    for (const KeyFrameMarker& m : kf.markers) {
      if (m.weight < 1.0 || !m.resolved) continue;
      const Rigid3d map_from_camera = kf.camera_from_world.Inverse();
      const Rigid3d marker_from_camera = m.camera_from_marker[0].Inverse();
      views[m.id].push_back({map_from_camera.translation, marker_from_camera.translation, map_from_camera.rotation,
                             marker_from_camera.rotation, id});
      if (observations) ++*observations;
      any = true;
    }
    if (keyframes) *keyframes += any;
  }
  return views;
}

}  // namespace

std::vector<KeyFrameMarker> StaticMarkerEvidence(const std::vector<AdmittedMarker>& admitted,
                                                 const MetricOptions& options) {
  std::vector<KeyFrameMarker> evidence;
  for (const AdmittedMarker& a : admitted) {
    const bool assist = !a.accepted && a.ambiguity == MarkerAmbiguity::kAssistOnly && a.best() &&
                        a.reason != "undeclared_id";
    if (!a.accepted && !assist) continue;
    KeyFrameMarker m;
    m.id = a.detection.id;
    m.side_m = a.side_m;
    m.corners_px = a.detection.corners_px;
    m.weight = a.accepted ? 1.0 : options.assist_weight;
    m.resolved = a.accepted && a.ambiguity == MarkerAmbiguity::kResolved;
    for (const MarkerPoseHypothesis& h : a.hypotheses) m.camera_from_marker.push_back(h.camera_from_marker);
    m.rms_px = a.rms_px;
    evidence.push_back(m);
  }
  return evidence;
}

const KeyFrameMarker* StrongestSeed(const std::vector<KeyFrameMarker>& markers, const MetricOptions& options) {
  const KeyFrameMarker* best = nullptr;
  double best_side = 0.0;
  for (const KeyFrameMarker& m : markers) {
    if (m.weight < 1.0 || !m.resolved || m.rms_px > options.seed_max_rms_px) continue;
    double side = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 4; ++k) side = std::min(side, (m.corners_px[k] - m.corners_px[(k + 1) % 4]).norm());
    if (side < options.seed_min_side_px || side <= best_side) continue;
    best = &m;
    best_side = side;
  }
  return best;
}

double MedianMarkerDistance(const std::vector<KeyFrameMarker>& markers) {
  std::vector<double> distances;
  for (const KeyFrameMarker& m : markers)
    if (!m.camera_from_marker.empty()) distances.push_back(m.camera_from_marker[0].translation.norm());
  if (distances.empty()) return 0.0;
  std::nth_element(distances.begin(), distances.begin() + distances.size() / 2, distances.end());
  return distances[distances.size() / 2];
}

MarkerPose PoseFromMarkers(const Camera& camera, const Map& map, const std::vector<KeyFrameMarker>& markers,
                           const std::optional<Rigid3d>& predicted, const MetricOptions& options) {
  MarkerPose result;
  std::vector<const KeyFrameMarker*> visible;
  bool resolved = false;
  for (const KeyFrameMarker& m : markers) {
    const auto it = map.markers().find(m.id);
    if (m.weight < 1.0 || it == map.markers().end() || !it->second.registered) continue;
    visible.push_back(&m);
    resolved = resolved || m.resolved;
  }
  if (visible.empty()) {
    result.reason = "no_registered_anchor";
    return result;
  }
  // One unresolved marker cannot pick its own branch (DESIGN.md §5).
  if (visible.size() == 1 && !resolved) {
    result.reason = "unresolved_alone";
    return result;
  }
  std::vector<Rigid3d> starts;
  for (const KeyFrameMarker* m : visible) {
    const Rigid3d world_from_marker = map.markers().at(m->id).world_from_marker;
    for (const Rigid3d& h : m->camera_from_marker) starts.push_back(h * world_from_marker.Inverse());
  }
  if (predicted) starts.push_back(*predicted);
  // Consensus over anchors: every start is scored by how many visible anchors it explains
  // (then by their RMS); those it does not explain leave the joint solve.
  const Rigid3d* best_start = nullptr;
  int best_count = -1;
  double best_sum = 0.0;
  for (const Rigid3d& start : starts) {
    int count = 0;
    double sum = 0.0;
    for (const KeyFrameMarker* m : visible) {
      const MarkerLandmark& landmark = map.markers().at(m->id);
      const double rms = MarkerObservationRms(camera, start, landmark.world_from_marker, landmark.side_m, m->corners_px);
      if (!(rms <= 2.0 * options.max_marker_rms_px)) continue;
      ++count;
      sum += rms * rms;
    }
    if (count > best_count || (count == best_count && sum < best_sum)) {
      best_start = &start;
      best_count = count;
      best_sum = sum;
    }
  }
  if (!best_start) {
    result.reason = "no_pose_hypothesis";
    return result;
  }
  std::vector<int> excluded;
  for (const KeyFrameMarker* m : visible) {
    const MarkerLandmark& landmark = map.markers().at(m->id);
    const double rms =
        MarkerObservationRms(camera, *best_start, landmark.world_from_marker, landmark.side_m, m->corners_px);
    if (!(rms <= 2.0 * options.max_marker_rms_px)) excluded.push_back(m->id);
  }
  JointBundleProblem problem;
  problem.camera_from_world = {*best_start};
  problem.camera_fixed = {false};
  std::vector<int> ids;
  AddFixedAnchors(map, markers, excluded, &problem, &ids);
  const JointBundleSummary summary = SolveJointBundle(camera, &problem, JointOptions(options, 20));
  const double rms = FullWeightRms(problem, summary).first;
  if (!summary.usable || !std::isfinite(rms)) {
    result.reason = "marker_rms";
    return result;
  }
  result.camera_from_world = problem.camera_from_world[0];
  result.rms_px = rms;
  for (size_t i = 0; i < ids.size(); ++i)
    if (problem.marker_observations[i].weight >= 1.0) result.marker_ids.push_back(ids[i]);
  // DESIGN.md §4: the pose is accepted at a corner RMS of its anchors within the limit, as in
  // the marker-only reconstruction; a single anchor above it is reported by the frame's
  // anchor consistency (residual-warning), and one far above it already left the solve.
  result.ok = rms <= options.max_marker_rms_px;
  result.reason = result.ok ? "ok" : "marker_rms";
  // Subset-switch veto (DESIGN.md §5): a pose that leaves >= 2 of >= 3 visible anchors
  // unexplained and jumps away from the prediction is a different subset's story.
  const int unexplained = static_cast<int>(visible.size() - result.marker_ids.size());
  if (result.ok && predicted && visible.size() >= 3 && unexplained >= options.subset_veto_min_unexplained &&
      (result.camera_from_world.Inverse().translation - predicted->Inverse().translation).norm() >
          options.subset_veto_jump_m) {
    result.ok = false;
    result.reason = "subset_switch_veto";
  }
  return result;
}

JointPoseResult RefinePoseWithMarkers(const Camera& camera, const Map& map, const OrbFeatures& features,
                                      const std::vector<std::pair<int, MapPointId>>& point_matches,
                                      const std::vector<KeyFrameMarker>& markers, const Rigid3d& camera_from_world,
                                      const MetricOptions& options) {
  JointPoseResult result;
  result.camera_from_world = camera_from_world;
  std::vector<int> excluded;
  for (int round = 0; round < 2; ++round) {
    JointBundleProblem problem;
    problem.camera_from_world = {result.camera_from_world};
    problem.camera_fixed = {false};
    for (const auto& [index, point] : point_matches) {
      const OrbKeypoint& k = features.keypoints[index];
      problem.point_observations.push_back(
          {0, static_cast<int>(problem.points.size()), k.pixel, std::pow(1.2, k.octave)});
      problem.points.push_back(map.map_point(point).position_world);
    }
    problem.point_fixed.assign(problem.points.size(), true);
    std::vector<int> ids;
    AddFixedAnchors(map, markers, excluded, &problem, &ids);
    if (problem.marker_observations.empty()) return result;
    const JointBundleSummary summary = SolveJointBundle(camera, &problem, JointOptions(options, 10));
    if (!summary.usable) return result;
    std::vector<int> conflicting;
    for (size_t i = 0; i < ids.size(); ++i)
      if (summary.marker_rms_px[i] > options.max_marker_rms_px) conflicting.push_back(ids[i]);
    if (!conflicting.empty() && round == 0) {
      excluded = conflicting;  // solve again without the markers the ORB evidence contradicts
      for (size_t i = 0; i < ids.size(); ++i)
        if (problem.marker_observations[i].weight >= 1.0 &&
            std::find(conflicting.begin(), conflicting.end(), ids[i]) != conflicting.end())
          result.conflicting_ids.push_back(ids[i]);
      continue;
    }
    result.camera_from_world = problem.camera_from_world[0];
    const auto [rms, worst] = FullWeightRms(problem, summary);
    result.marker_rms_px = rms;
    for (size_t i = 0; i < ids.size(); ++i)
      if (problem.marker_observations[i].weight >= 1.0 && summary.marker_rms_px[i] <= options.max_marker_rms_px)
        result.marker_ids.push_back(ids[i]);
    return result;
  }
  return result;
}

std::vector<int> RegisterAnchors(const Camera& camera, Map* map, const MetricOptions& options,
                                 std::vector<std::string>* details) {
  struct Estimate {
    Rigid3d world_from_marker;
    Eigen::Vector3d centre;
    double distance_m;
    KeyFrameId keyframe;
    const KeyFrameMarker* observation;
  };
  std::map<int, std::vector<Estimate>> estimates;
  std::map<int, double> sides;
  for (const auto& [id, kf] : map->keyframes()) {
    for (const KeyFrameMarker& m : kf.markers) {
      const auto it = map->markers().find(m.id);
      if (it != map->markers().end() && it->second.registered) continue;
      sides[m.id] = m.side_m;
      if (m.weight < 1.0 || !m.resolved) continue;
      const Rigid3d world_from_camera = kf.camera_from_world.Inverse();
      estimates[m.id].push_back({world_from_camera * m.camera_from_marker[0], world_from_camera.translation,
                                 m.camera_from_marker[0].translation.norm(), id, &m});
    }
  }
  std::vector<int> registered;
  for (const auto& [id, side] : sides) {
    MarkerLandmark& landmark = map->mutable_marker(id);  // a candidate from its first sighting
    landmark.id = id;
    landmark.side_m = side;
    const auto found = estimates.find(id);
    if (found == estimates.end() || static_cast<int>(found->second.size()) < options.registration_min_keyframes)
      continue;
    const std::vector<Estimate>& list = found->second;
    double baseline = 0.0;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const Estimate& a : list) {
      mean += a.world_from_marker.translation / static_cast<double>(list.size());
      for (const Estimate& b : list) baseline = std::max(baseline, (a.centre - b.centre).norm());
    }
    if (baseline < options.registration_min_baseline_m) continue;
    // The estimate nearest the mean is the representative; all must agree with it.
    const Estimate* representative = &list[0];
    for (const Estimate& e : list)
      if ((e.world_from_marker.translation - mean).norm() <
          (representative->world_from_marker.translation - mean).norm())
        representative = &e;
    bool agree = true;
    for (const Estimate& e : list) {
      const double allowed = options.registration_max_disagreement_m + 0.03 * e.distance_m;
      agree = agree && (e.world_from_marker.translation - representative->world_from_marker.translation).norm() <= allowed &&
              AngleDeg(e.world_from_marker.rotation, representative->world_from_marker.rotation) <=
                  options.registration_max_disagreement_deg;
    }
    if (!agree) continue;
    const Rigid3d world_from_marker(representative->world_from_marker.rotation, mean);
    // Positive depth and a bounded residual in every keyframe that saw it.
    bool explained = true;
    double worst = 0.0;
    for (const Estimate& e : list) {
      const Rigid3d& camera_from_world = map->keyframe(e.keyframe).camera_from_world;
      const double rms =
          MarkerObservationRms(camera, camera_from_world, world_from_marker, side, e.observation->corners_px);
      explained = explained && std::isfinite(rms) && rms <= 2.0 * options.max_marker_rms_px &&
                  (camera_from_world * world_from_marker).translation.z() > 0;
      worst = std::max(worst, rms);
    }
    if (!explained) continue;
    landmark.world_from_marker = world_from_marker;
    landmark.registered = true;
    registered.push_back(id);
    if (details)
      details->push_back("marker " + std::to_string(id) + ": " + std::to_string(list.size()) + " keyframes, baseline " +
                         std::to_string(baseline) + " m, worst rms " + std::to_string(worst) + " px");
  }
  return registered;
}

MetricisationResult TryMetricise(const Camera& camera, Map* map, const MetricOptions& options) {
  MetricisationResult result;
  int keyframes_with_evidence = 0;
  std::map<int, std::vector<Correspondence>> centres = AnchorViews(*map, &result.observations, &keyframes_with_evidence);
  result.keyframes = keyframes_with_evidence;
  if (result.observations < options.scale_min_observations || keyframes_with_evidence < options.scale_min_keyframes) {
    result.reason = "too_few_marker_observations";
    return result;
  }
  int best = -1;
  for (const auto& [id, list] : centres)
    if (best < 0 || list.size() > centres[best].size()) best = id;
  const auto& list = centres[best];
  result.marker = best;
  if (static_cast<int>(list.size()) < options.scale_min_keyframes) {
    result.reason = "too_few_keyframes_on_one_anchor";
    return result;
  }
  for (const Correspondence& a : list)
    for (const Correspondence& b : list)
      result.translation_m = std::max(result.translation_m, (a.centre_marker - b.centre_marker).norm());
  if (result.translation_m < options.scale_min_translation_m) {
    result.reason = "too_little_marker_translation";
    return result;
  }
  const std::optional<Sim3d> fitted = FitSimilarity(list);
  if (!fitted) {
    result.reason = "degenerate_alignment";
    return result;
  }
  const Sim3d marker_from_map = *fitted;
  const double scale = marker_from_map.scale();
  double squared = 0.0;
  for (const Correspondence& c : list) squared += (marker_from_map * c.centre_map - c.centre_marker).squaredNorm();
  result.residual_m = std::sqrt(squared / list.size());
  result.scale = scale;
  if (result.residual_m > options.scale_max_residual_ratio * result.translation_m) {
    result.reason = "inconsistent_marker_translation";
    return result;
  }
  // Commit atomically: apply, check the anchor is explained in every keyframe, else restore.
  const Map backup = *map;
  map->ApplySimilarity(marker_from_map);
  MarkerLandmark& anchor = map->mutable_marker(best);
  anchor.id = best;
  anchor.world_from_marker = Rigid3d();
  anchor.registered = true;
  for (const auto& [id, kf] : map->keyframes()) {
    for (const KeyFrameMarker& m : kf.markers) {
      if (m.id != best || m.weight < 1.0) continue;
      anchor.side_m = m.side_m;
      const double rms = MarkerObservationRms(camera, kf.camera_from_world, anchor.world_from_marker, m.side_m, m.corners_px);
      if (!std::isfinite(rms) || rms > 4.0 * options.max_marker_rms_px) {
        *map = backup;
        result.reason = "anchor_not_explained_after_scaling";
        return result;
      }
    }
  }
  map->SetMetric();
  result.committed = true;
  result.reason = "ok";
  return result;
}

ReanchorResult TryReanchor(const Camera& camera, Map* map, const MetricOptions& options) {
  ReanchorResult result;
  result.reason = "no_candidate_anchor";
  if (!options.reanchoring || !map->metric()) return result;
  std::map<int, std::vector<Correspondence>> views = AnchorViews(*map, nullptr, nullptr);
  int best = -1;
  for (const auto& [id, list] : views) {
    const auto it = map->markers().find(id);
    if (it != map->markers().end() && it->second.registered) continue;
    if (best < 0 || list.size() > views[best].size()) best = id;
  }
  if (best < 0) return result;
  const std::vector<Correspondence>& list = views[best];
  result.marker = best;
  if (static_cast<int>(list.size()) < options.scale_min_keyframes) {
    result.reason = "too_few_keyframes";
    return result;
  }
  const std::optional<Sim3d> fitted = FitSimilarity(list);
  if (!fitted) {
    result.reason = "degenerate_alignment";
    return result;
  }
  // The scale and its uncertainty from the travel between pairs of B-region keyframes.
  std::vector<double> ratios;
  for (size_t i = 0; i < list.size(); ++i)
    for (size_t j = i + 1; j < list.size(); ++j) {
      const double measured = (list[i].centre_marker - list[j].centre_marker).norm();
      const double in_map = (list[i].centre_map - list[j].centre_map).norm();
      if (measured >= options.scale_min_translation_m && in_map > 0) ratios.push_back(measured / in_map);
    }
  if (ratios.size() < 2) {
    result.reason = "too_little_marker_translation";
    return result;
  }
  double mean = 0.0, variance = 0.0;
  for (const double r : ratios) mean += r / ratios.size();
  for (const double r : ratios) variance += (r - mean) * (r - mean) / (ratios.size() - 1);
  result.scale = fitted->scale();
  result.sigma = std::sqrt(variance / ratios.size());
  const double discrepancy = std::abs(result.scale - 1.0);
  if (discrepancy <= options.reanchor_min_discrepancy || discrepancy <= options.reanchor_min_sigmas * result.sigma) {
    result.reason = "scale_consistent";
    return result;
  }
  result.attempted = true;
  // Region B: every keyframe since B was first seen, held at the measured scale. Region A:
  // the earlier keyframes that see registered anchors, fixed.
  KeyFrameId first_b = list.front().keyframe;
  for (const Correspondence& c : list) first_b = std::min(first_b, c.keyframe);
  const std::map<KeyFrameId, int> nodes = KeyFrameNodes(*map);
  std::map<KeyFrameId, Sim3d> before;
  for (const auto& [id, kf] : map->keyframes()) before[id] = Sim3d(kf.camera_from_world);
  std::vector<Sim3d> values(nodes.size());
  std::vector<bool> fixed(nodes.size(), false), held(nodes.size(), false);
  for (const auto& [id, kf] : map->keyframes()) {
    const int n = nodes.at(id);
    values[n] = before[id];
    if (!(id < first_b)) {
      values[n].log_scale = -std::log(result.scale);  // camera units become metres
      held[n] = true;
      ++result.region_keyframes;
      continue;
    }
    const bool sees_anchor = std::any_of(kf.markers.begin(), kf.markers.end(), [&](const KeyFrameMarker& m) {
      const auto it = map->markers().find(m.id);
      return m.weight >= 1.0 && it != map->markers().end() && it->second.registered;
    });
    fixed[n] = sees_anchor;
    result.fixed_keyframes += sees_anchor;
  }
  if (result.fixed_keyframes == 0) {
    result.reason = "no_anchor_region";
    return result;
  }
  std::vector<PoseGraphEdge> edges;
  std::set<std::pair<KeyFrameId, KeyFrameId>> inserted;
  AddEssentialEdges(*map, nodes, before, 100, &inserted, &edges);
  PoseGraphOptions graph;
  graph.max_iterations = 100;
  if (!SolvePoseGraph(&values, fixed, edges, graph, &held).usable) {
    result.reason = "graph_failed";
    return result;
  }
  std::map<KeyFrameId, Sim3d> after;
  for (const auto& [id, n] : nodes) after[id] = values[n];
  // Commit gate: B must now register consistently; otherwise nothing changes.
  const Map backup = *map;
  ApplyKeyFrameSimilarities(map, before, after);
  const std::vector<int> registered = RegisterAnchors(camera, map, options, &result.registrations);
  if (std::find(registered.begin(), registered.end(), best) == registered.end()) {
    *map = backup;
    result.registrations.clear();
    result.reason = "anchor_inconsistent_after_correction";
    return result;
  }
  result.committed = true;
  result.reason = "ok";
  return result;
}

}  // namespace monotag
