#include "metric/marker_tracking.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>

#include "monotag/backend/joint_bundle_adjustment.h"
#include "monotag/core/angles.h"
#include "marker_side_fit.h"
#include "metric/anchor_views.h"

namespace monotag {
namespace {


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
    m.accepted = a.accepted;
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
  // One unresolved marker cannot pick its own branch (docs/method.md).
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
  JointBundleSummary summary;
  std::vector<int> ids;
  double rms = std::numeric_limits<double>::infinity();
  for (;;) {
    problem = JointBundleProblem();
    problem.camera_from_world = {*best_start};
    problem.camera_fixed = {false};
    ids.clear();
    AddFixedAnchors(map, markers, excluded, &problem, &ids);
    summary = SolveJointBundle(camera, &problem, JointOptions(options, 20));
    rms = FullWeightRms(problem, summary).first;
    if (!summary.usable || !std::isfinite(rms) || rms <= options.max_marker_rms_px) break;
    // Above the limit: an anchor far off at the refined pose leaves the solve too, as one
    // far off at the start did (the worst first; at least two anchors stay).
    int worst = -1, full_weight = 0;
    double worst_rms = 2.0 * options.max_marker_rms_px;
    for (size_t i = 0; i < ids.size(); ++i) {
      if (problem.marker_observations[i].weight < 1.0) continue;
      ++full_weight;
      if (summary.marker_rms_px[i] > worst_rms) worst_rms = summary.marker_rms_px[i], worst = static_cast<int>(i);
    }
    if (worst < 0 || full_weight < 3) break;
    excluded.push_back(ids[worst]);
  }
  if (!summary.usable || !std::isfinite(rms)) {
    result.reason = "marker_rms";
    return result;
  }
  result.camera_from_world = problem.camera_from_world[0];
  result.rms_px = rms;
  for (size_t i = 0; i < ids.size(); ++i)
    if (problem.marker_observations[i].weight >= 1.0) result.marker_ids.push_back(ids[i]);
  // docs/outputs.md: the pose is accepted at a corner RMS of its anchors within the limit, as in
  // the marker-only reconstruction; a single anchor above it is reported by the frame's
  // anchor consistency (residual-warning), and one far above it already left the solve.
  result.ok = rms <= options.max_marker_rms_px;
  result.reason = result.ok ? "ok" : "marker_rms";
  // Subset-switch veto (docs/method.md): a pose that leaves >= 2 of >= 3 visible anchors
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

namespace {

// The largest distance between two camera centres.
double Baseline(const std::vector<Eigen::Vector3d>& centres) {
  double baseline = 0.0;
  for (const Eigen::Vector3d& a : centres)
    for (const Eigen::Vector3d& b : centres) baseline = std::max(baseline, (a - b).norm());
  return baseline;
}

// A marker's single-view estimates: the mean of their positions and the one nearest it.
struct EstimateCentre {
  Eigen::Vector3d mean;
  size_t nearest;
};
EstimateCentre MeanAndNearest(const std::vector<Rigid3d>& estimates) {
  EstimateCentre centre{Eigen::Vector3d::Zero(), 0};
  for (const Rigid3d& e : estimates) centre.mean += e.translation / static_cast<double>(estimates.size());
  for (size_t i = 1; i < estimates.size(); ++i)
    if ((estimates[i].translation - centre.mean).norm() < (estimates[centre.nearest].translation - centre.mean).norm())
      centre.nearest = i;
  return centre;
}

bool IsRegistered(const Map& map, int id) {
  const auto it = map.markers().find(id);
  return it != map.markers().end() && it->second.registered;
}

// A marker seen by keyframes held at their map poses, solved from `start` on their corners
// alone: its pose and the worst view's corner RMS.
std::pair<Rigid3d, double> SolveAtKeyFrames(const Camera& camera,
                                            const std::vector<std::pair<const KeyFrame*, const KeyFrameMarker*>>& seen,
                                            const Rigid3d& start, double side, const MetricOptions& options) {
  JointBundleProblem problem;
  problem.world_from_marker = {start};
  problem.side_m = {side};
  problem.marker_fixed = {false};
  for (const auto& [kf, m] : seen) {
    problem.marker_observations.push_back(CornerObservation(*m, static_cast<int>(problem.camera_from_world.size()), 0));
    problem.camera_from_world.push_back(kf->camera_from_world);
    problem.camera_fixed.push_back(true);
  }
  const JointBundleSummary summary = SolveJointBundle(camera, &problem, JointOptions(options, 20));
  double worst = summary.usable ? 0.0 : std::numeric_limits<double>::infinity();
  for (size_t i = 0; summary.usable && i < seen.size(); ++i) {
    const double rms = summary.marker_rms_px[i];
    worst = std::isfinite(rms) ? std::max(worst, rms) : std::numeric_limits<double>::infinity();
    if ((seen[i].first->camera_from_world * problem.world_from_marker[0]).translation.z() <= 0)
      worst = std::numeric_limits<double>::infinity();
  }
  return {problem.world_from_marker[0], worst};
}

// The pose of a marker whose single views all stay ambiguous, from the views together: each
// hypothesis of its first views is solved at the keyframes' map poses; the best must explain
// every view within twice max_marker_rms_px, and every solution of the other flip (its plane
// more than 10 deg away) must leave its worst view above 1 px and 4 times the best's, or
// nothing is decided.
std::optional<Rigid3d> ResolveAcrossViews(const Camera& camera,
                                          const std::vector<std::pair<const KeyFrame*, const KeyFrameMarker*>>& seen,
                                          double side, const MetricOptions& options) {
  constexpr size_t kHypothesisViews = 4;
  std::vector<std::pair<Rigid3d, double>> solved;
  for (size_t v = 0; v < seen.size() && v < kHypothesisViews; ++v)
    for (const Rigid3d& camera_from_marker : seen[v].second->camera_from_marker)
      solved.push_back(SolveAtKeyFrames(camera, seen, seen[v].first->camera_from_world.Inverse() * camera_from_marker,
                                        side, options));
  if (solved.empty()) return std::nullopt;
  const auto best = std::min_element(solved.begin(), solved.end(),
                                     [](const auto& a, const auto& b) { return a.second < b.second; });
  const double gate_px = 2.0 * options.max_marker_rms_px;
  if (!(best->second <= gate_px)) return std::nullopt;
  const Eigen::Vector3d normal = best->first.rotation * Eigen::Vector3d::UnitZ();
  // The other flip must leave a view clearly unexplained: above 1 px and 4 times the best.
  const double excluded_px = std::max(1.0, 4.0 * best->second);
  for (const auto& [pose, worst] : solved)
    if (std::acos(std::clamp(normal.dot(pose.rotation * Eigen::Vector3d::UnitZ()), -1.0, 1.0)) * kRadToDeg > 10.0 &&
        worst <= excluded_px)
      return std::nullopt;  // the other flip explains the views too
  return best->first;
}

// The second registration path (MetricOptions::register_from_marker_poses): candidates seen
// in keyframes beside registered anchors, placed by a corners-only solve over those keyframes
// held at their map poses. One multi-view solve is unambiguous where single views flip; free
// keyframes would let a small fixed anchor's weak tilt rotate the new anchors off the map
// (marker_board with single views refused: 3 deg off on the next frames, 6.1 mm ATE).
std::vector<int> RegisterFromMarkerPoses(const Camera& camera, Map* map, const MetricOptions& options,
                                         const std::set<int>& awaiting, std::vector<std::string>* details) {
  const auto is_candidate = [&](int id) {
    const auto it = map->markers().find(id);
    return it != map->markers().end() && !it->second.registered && !it->second.side_contradicted &&
           !awaiting.count(id);
  };
  std::vector<KeyFrameId> keyframes;
  std::map<int, std::vector<Rigid3d>> starts;  // candidate -> single-view estimates in the map
  std::map<int, std::vector<std::pair<const KeyFrame*, const KeyFrameMarker*>>> views;  // candidate -> its views
  for (const auto& [id, kf] : map->keyframes()) {
    bool anchor = false, candidate = false;
    for (const KeyFrameMarker& m : kf.markers) {
      if (m.weight < 1.0) continue;
      anchor = anchor || IsRegistered(*map, m.id);
      candidate = candidate || is_candidate(m.id);
    }
    if (!anchor || !candidate) continue;
    keyframes.push_back(id);
    for (const KeyFrameMarker& m : kf.markers) {
      if (m.weight < 1.0 || !is_candidate(m.id)) continue;
      views[m.id].push_back({&kf, &m});
      if (m.resolved) starts[m.id].push_back(kf.camera_from_world.Inverse() * m.camera_from_marker[0]);
    }
  }
  // A candidate no single view resolves (a small marker, IPPE-ambiguous in every view) starts
  // from the hypothesis its views explain when the views exclude the other flip.
  for (const auto& [id, seen] : views)
    if (!starts.count(id) && static_cast<int>(seen.size()) >= options.registration_min_keyframes)
      if (const auto start = ResolveAcrossViews(camera, seen, map->markers().at(id).side_m, options))
        starts[id].push_back(*start);
  if (keyframes.empty() || starts.empty()) return {};
  JointBundleProblem problem;
  std::map<int, int> marker_slot;
  const auto add_marker = [&](int id, const Rigid3d& world_from_marker, double side, bool fixed) {
    marker_slot[id] = static_cast<int>(problem.world_from_marker.size());
    problem.world_from_marker.push_back(world_from_marker);
    problem.side_m.push_back(side);
    problem.marker_fixed.push_back(fixed);
  };
  for (const auto& [id, estimates] : starts) {
    // The estimate nearest the mean position starts it, at the mean position.
    const EstimateCentre centre = MeanAndNearest(estimates);
    add_marker(id, Rigid3d(estimates[centre.nearest].rotation, centre.mean), map->markers().at(id).side_m, false);
  }
  std::vector<std::pair<KeyFrameId, const KeyFrameMarker*>> observed;  // per marker observation
  for (size_t k = 0; k < keyframes.size(); ++k) {
    const KeyFrame& kf = map->keyframe(keyframes[k]);
    problem.camera_from_world.push_back(kf.camera_from_world);
    problem.camera_fixed.push_back(true);
    for (const KeyFrameMarker& m : kf.markers) {
      if (m.weight < 1.0) continue;
      if (!marker_slot.count(m.id)) {
        if (!IsRegistered(*map, m.id)) continue;
        const MarkerLandmark& anchor = map->markers().at(m.id);
        add_marker(m.id, anchor.world_from_marker, anchor.side_m, true);
      }
      problem.marker_observations.push_back(CornerObservation(m, static_cast<int>(k), marker_slot.at(m.id)));
      observed.push_back({keyframes[k], &m});
    }
  }
  const JointBundleSummary summary = SolveJointBundle(camera, &problem, JointOptions(options, 30));
  if (!summary.usable) return {};
  const double gate_px = 2.0 * options.max_marker_rms_px;
  // The map's keyframes must explain the registered anchors: otherwise the markers tell
  // another story than the map, and nothing registers from it.
  for (size_t i = 0; i < observed.size(); ++i)
    if (IsRegistered(*map, observed[i].second->id) && !(summary.marker_rms_px[i] <= gate_px)) return {};
  std::vector<int> registered;
  for (const auto& [id, estimates] : starts) {
    const int slot = marker_slot.at(id);
    const Rigid3d& world_from_marker = problem.world_from_marker[slot];
    std::vector<Eigen::Vector3d> centres;
    std::vector<MarkerSideView> side_views;
    bool explained = true;
    double worst = 0.0;
    for (size_t i = 0; i < observed.size(); ++i) {
      if (observed[i].second->id != id) continue;
      const int camera_slot = problem.marker_observations[i].camera;
      const Rigid3d& camera_from_world = problem.camera_from_world[camera_slot];
      explained = explained && summary.marker_rms_px[i] <= gate_px &&
                  (camera_from_world * world_from_marker).translation.z() > 0;
      worst = std::max(worst, summary.marker_rms_px[i]);
      const Eigen::Vector3d centre = camera_from_world.Inverse().translation;
      centres.push_back(centre);
      if (observed[i].second->resolved)
        side_views.push_back(
            {centre, (camera_from_world.Inverse() * observed[i].second->camera_from_marker[0]).translation - centre});
    }
    const double baseline = Baseline(centres);
    if (!explained || static_cast<int>(centres.size()) < options.registration_min_keyframes ||
        baseline < options.registration_min_baseline_m)
      continue;
    MarkerLandmark& landmark = map->mutable_marker(id);
    const MarkerSideFit side_fit = FitMarkerSide(side_views);
    if (SideContradicted(side_fit, options.max_side_disagreement)) {
      landmark.side_contradicted = true;
      landmark.measured_side_m = side_fit.ratio * landmark.side_m;
      continue;
    }
    landmark.world_from_marker = world_from_marker;
    landmark.registered = true;
    registered.push_back(id);
    if (details)
      details->push_back("marker " + std::to_string(id) + ": " + std::to_string(centres.size()) +
                         " keyframes beside registered anchors, baseline " + std::to_string(baseline) +
                         " m, worst rms " + std::to_string(worst) + " px (corners-only solve)");
  }
  return registered;
}

// A closure-checked anchor too few single views resolve (small and far: IPPE-ambiguous),
// once the interval closure has fixed the map's scale around it: its views together decide
// the flip and place it (ResolveAcrossViews), under the usual baseline and side checks.
std::optional<Rigid3d> PlaceAcrossViews(const Camera& camera, const Map& map, int id, double side,
                                        const MetricOptions& options, MarkerLandmark* landmark, double* baseline) {
  std::vector<std::pair<const KeyFrame*, const KeyFrameMarker*>> seen;
  for (const auto& [kf_id, kf] : map.keyframes())
    for (const KeyFrameMarker& m : kf.markers)
      if (m.id == id && m.weight >= 1.0 && !m.camera_from_marker.empty()) seen.push_back({&kf, &m});
  if (static_cast<int>(seen.size()) < options.registration_min_keyframes) return std::nullopt;
  std::vector<Eigen::Vector3d> centres;
  for (const auto& [kf, m] : seen) centres.push_back(kf->camera_from_world.Inverse().translation);
  *baseline = Baseline(centres);
  if (*baseline < options.registration_min_baseline_m) return std::nullopt;
  const std::optional<Rigid3d> placed = ResolveAcrossViews(camera, seen, side, options);
  if (!placed) return std::nullopt;
  // Each view's own offset to the marker at the declared side (its flips' mean: the flips
  // differ in tilt, hardly in position).
  std::vector<MarkerSideView> side_views;
  for (size_t i = 0; i < seen.size(); ++i) {
    const KeyFrameMarker& m = *seen[i].second;
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();
    for (const Rigid3d& h : m.camera_from_marker) offset += h.translation / static_cast<double>(m.camera_from_marker.size());
    side_views.push_back({centres[i], seen[i].first->camera_from_world.Inverse().rotation * offset});
  }
  const MarkerSideFit side_fit = FitMarkerSide(side_views);
  if (SideContradicted(side_fit, options.max_side_disagreement)) {
    landmark->side_contradicted = true;
    landmark->measured_side_m = side_fit.ratio * side;
    return std::nullopt;
  }
  return placed;
}

}  // namespace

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
  const std::set<int> awaiting = AnchorsAwaitingClosure(*map);
  for (const auto& [id, kf] : map->keyframes()) {
    for (const KeyFrameMarker& m : kf.markers) {
      const auto it = map->markers().find(m.id);
      if (it != map->markers().end() && (it->second.registered || it->second.side_contradicted)) continue;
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
    const bool too_few_resolved =
        found == estimates.end() || static_cast<int>(found->second.size()) < options.registration_min_keyframes;
    if (!awaiting.count(id) && too_few_resolved && landmark.closure_checked) {
      double baseline = 0.0;
      if (const auto placed = PlaceAcrossViews(camera, *map, id, side, options, &landmark, &baseline)) {
        landmark.world_from_marker = *placed;
        landmark.registered = true;
        registered.push_back(id);
        if (details)
          details->push_back("marker " + std::to_string(id) + ": baseline " + std::to_string(baseline) +
                             " m, too few views resolved alone, placed by its views together");
      }
      continue;
    }
    if (awaiting.count(id) || too_few_resolved) continue;
    const std::vector<Estimate>& list = found->second;
    std::vector<Eigen::Vector3d> centres;
    std::vector<Rigid3d> placed;
    for (const Estimate& e : list) {
      centres.push_back(e.centre);
      placed.push_back(e.world_from_marker);
    }
    const double baseline = Baseline(centres);
    if (baseline < options.registration_min_baseline_m) continue;
    // Its views at the declared side against the map's scale: a side typed wrong in
    // markers.json would otherwise enter the factor graph and bend the map to fit it.
    std::vector<MarkerSideView> side_views;
    for (const Estimate& e : list)
      side_views.push_back({e.centre, e.world_from_marker.translation - e.centre});
    const MarkerSideFit side_fit = FitMarkerSide(side_views);
    if (SideContradicted(side_fit, options.max_side_disagreement)) {
      landmark.side_contradicted = true;
      landmark.measured_side_m = side_fit.ratio * side;
      continue;
    }
    // The estimate nearest the mean is the representative; all must agree with it.
    const EstimateCentre centre = MeanAndNearest(placed);
    const Eigen::Vector3d& mean = centre.mean;
    const Estimate* representative = &list[centre.nearest];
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
  if (options.register_from_marker_poses)
    for (const int id : RegisterFromMarkerPoses(camera, map, options, awaiting, details)) registered.push_back(id);
  return registered;
}

MetricisationResult TryMetricise(const Camera& camera, Map* map, const MetricOptions& options) {
  MetricisationResult result;
  int keyframes_with_evidence = 0;
  std::map<int, std::vector<AnchorView>> centres = AnchorViews(*map, &result.observations, &keyframes_with_evidence);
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
  result.translation_m = MarkerTravel(list);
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
  for (const AnchorView& c : list) squared += (marker_from_map * c.centre_map - c.centre_marker).squaredNorm();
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

}  // namespace monotag
