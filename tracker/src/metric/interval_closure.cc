#include "metric/interval_closure.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "monotag/backend/pose_graph.h"
#include "monotag/frontend/marker_admission.h"
#include "metric/anchor_ranges.h"
#include "metric/anchor_views.h"
#include "slam/local_mapping.h"
#include "slam/map_correction.h"

namespace monotag {
namespace {

// Corner noise of B's views, pooled from their fitted-square RMS (8 residuals, a 6-dof
// pose: the RMS sees 2 of every 8 degrees of freedom), never below `floor_px`.
double PooledCornerSigma(const std::vector<AnchorView>& views, double floor_px) {
  double squared = 0.0;
  for (const AnchorView& v : views) squared += v.observation->rms_px * v.observation->rms_px;
  return std::max(floor_px, std::sqrt(squared / views.size() * 8.0 / 2.0));
}

// Standard deviation of the fitted scale: from the corner noise propagated through each
// view's marker pose to its camera centre (the map's relative poses are far more precise),
// and from the fit's residuals when there are enough views to estimate them; the larger.
double ScaleSigma(const Camera& camera, const std::vector<AnchorView>& views,
                  const Sim3d& marker_from_map, double corner_sigma_px) {
  Eigen::Vector3d mean_map = Eigen::Vector3d::Zero(), mean_marker = Eigen::Vector3d::Zero();
  for (const AnchorView& v : views) {
    mean_map += v.centre_map / static_cast<double>(views.size());
    mean_marker += v.centre_marker / static_cast<double>(views.size());
  }
  double spread = 0.0, propagated = 0.0, squared_residuals = 0.0;
  for (const AnchorView& v : views) {
    const Eigen::Vector3d direction = marker_from_map.rotation * (v.centre_map - mean_map);
    spread += direction.squaredNorm();
    // The camera centre in the marker's frame is -R^T t; a left perturbation [rho, phi] of
    // camera_from_marker moves it by -R^T rho to first order.
    const Rigid3d& camera_from_marker = v.observation->camera_from_marker[0];
    const Eigen::Matrix3d rotation = camera_from_marker.rotation.toRotationMatrix();
    const Matrix6d pose_covariance =
        MarkerPoseCovariance(camera, camera_from_marker, v.observation->side_m, corner_sigma_px);
    const Eigen::Matrix3d centre_covariance =
        rotation.transpose() * pose_covariance.topLeftCorner<3, 3>() * rotation;
    propagated += direction.dot(centre_covariance * direction);
    const Eigen::Vector3d predicted = marker_from_map.scale() * direction + mean_marker;
    squared_residuals += (predicted - v.centre_marker).squaredNorm();
  }
  if (!(spread > 0)) return std::numeric_limits<double>::infinity();
  double sigma = std::sqrt(propagated) / spread;
  const int dof = 3 * static_cast<int>(views.size()) - 7;  // a similarity has 7
  if (dof > 0) sigma = std::max(sigma, std::sqrt(squared_residuals / dof / spread));
  return sigma;
}

// Closure-checks `marker` and the awaiting markers seen with it: one closure measures the
// scale of the region they share.
void ReleaseRegion(Map* map, int marker, const std::set<int>& awaiting) {
  std::set<int> region = {marker};
  for (const auto& [id, kf] : map->keyframes()) {
    const bool sees = std::any_of(kf.markers.begin(), kf.markers.end(),
                                  [&](const KeyFrameMarker& m) { return m.id == marker; });
    if (!sees) continue;
    for (const KeyFrameMarker& m : kf.markers)
      if (awaiting.count(m.id)) region.insert(m.id);
  }
  for (const int id : region) map->mutable_marker(id).closure_checked = true;
}

// The ORB background of the map (every keyframe's point observations) and the median
// depth of the points the B region (keyframes from `first_b` on) sees.
BackgroundFit MeasureBackground(const Camera& camera, const Map& map, KeyFrameId first_b) {
  BackgroundFit fit;
  double squared = 0.0;
  int positive = 0, projected = 0;
  std::vector<double> region_depths;
  for (const auto& [id, kf] : map.keyframes()) {
    for (size_t i = 0; i < kf.point_of_keypoint.size(); ++i) {
      if (!kf.point_of_keypoint[i].valid()) continue;
      const Eigen::Vector3d in_camera =
          kf.camera_from_world * map.map_point(kf.point_of_keypoint[i]).position_world;
      ++fit.observations;
      if (in_camera.z() <= 0) continue;
      ++positive;
      if (!(id < first_b)) region_depths.push_back(in_camera.z());
      const auto pixel = camera.Project(in_camera);
      if (!pixel) continue;
      squared += (*pixel - kf.keypoints[i].pixel).squaredNorm();
      ++projected;
    }
  }
  if (fit.observations > 0)
    fit.positive_fraction = static_cast<double>(positive) / fit.observations;
  if (projected > 0) fit.rms_px = std::sqrt(squared / projected);
  if (!region_depths.empty()) {
    std::nth_element(region_depths.begin(), region_depths.begin() + region_depths.size() / 2,
                     region_depths.end());
    fit.region_median_depth = region_depths[region_depths.size() / 2];
  }
  return fit;
}

// How well each edge knows its relative scale: the points both keyframes see, times the
// squared parallax between them (baseline over the points' median depth), relative to the
// median edge. Monocular scale drifts where this is small, so that is where a correction
// should go.
void WeighScaleByParallax(const Map& map, const std::map<KeyFrameId, int>& nodes,
                          std::vector<PoseGraphEdge>* edges) {
  std::vector<KeyFrameId> id_of(nodes.size());
  for (const auto& [id, n] : nodes) id_of[n] = id;
  std::vector<double> information;
  for (const PoseGraphEdge& e : *edges) {
    const KeyFrame& a = map.keyframe(id_of[e.i]);
    const KeyFrame& b = map.keyframe(id_of[e.j]);
    std::vector<double> depths;
    for (const MapPointId p : a.point_of_keypoint) {
      if (!p.valid() || !map.map_point(p).observations.count(b.id)) continue;
      depths.push_back((a.camera_from_world * map.map_point(p).position_world).z());
    }
    double info = 0.0;
    if (!depths.empty()) {
      std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
      const double depth = depths[depths.size() / 2];
      const double baseline =
          (a.camera_from_world.Inverse().translation - b.camera_from_world.Inverse().translation)
              .norm();
      if (depth > 0)
        info = static_cast<double>(depths.size()) * (baseline / depth) * (baseline / depth);
    }
    information.push_back(info);
  }
  std::vector<double> sorted = information;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted.empty() ? 0.0 : sorted[sorted.size() / 2];
  if (!(median > 0)) return;
  for (size_t k = 0; k < edges->size(); ++k)
    (*edges)[k].log_scale_weight = std::clamp(information[k] / median, 1e-3, 1e3);
}

}  // namespace

std::string ReanchorGateFailure(const BackgroundFit& before, const BackgroundFit& after,
                                const MetricOptions& options) {
  if (before.region_median_depth > 0 && after.region_median_depth > 0) {
    const double ratio = after.region_median_depth / before.region_median_depth;
    if (ratio < options.reanchor_min_depth_ratio || ratio > options.reanchor_max_depth_ratio)
      return "depth_ratio";
  }
  if (after.observations > 0 && after.positive_fraction < options.reanchor_min_positive_depth)
    return "negative_depth";
  if (after.rms_px > before.rms_px + options.reanchor_max_rms_increase_px) return "background_rms";
  if (before.rms_px <= options.reanchor_rms_ceiling_px &&
      after.rms_px > options.reanchor_rms_ceiling_px)
    return "background_rms";
  return "";
}

namespace {

// The Sim(3) correction of an interval whose scale was measured discrepant: region B held at
// the measured scale, region A fixed, the essential graph spreading the correction, then
// registration of B and a joint bundle adjustment, committed only through the gates.
IntervalClosureResult Reanchor(const Camera& camera, Map* map, const MetricOptions& options,
                               const LocalBundleOptions& bundle, KeyFrameId first_b, int best,
                               const std::set<int>& awaiting, IntervalClosureResult result) {
  // Region B: every keyframe since B was first seen (first_b), held at the measured scale.
  // Region A: the earlier keyframes that see registered anchors, fixed.
  const std::map<KeyFrameId, int> nodes = KeyFrameNodes(*map);
  std::map<KeyFrameId, Sim3d> before;
  for (const auto& [id, kf] : map->keyframes()) before[id] = Sim3d(kf.camera_from_world);
  std::vector<Sim3d> values(nodes.size());
  std::vector<bool> fixed(nodes.size(), false), held(nodes.size(), false);
  KeyFrameId last_a;  // the last keyframe before B that sees a registered anchor
  for (const auto& [id, kf] : map->keyframes()) {
    const int n = nodes.at(id);
    values[n] = before[id];
    if (!(id < first_b)) {
      values[n].log_scale = -std::log(result.scale);  // camera units become metres
      held[n] = true;
      ++result.region_keyframes;
      continue;
    }
    const bool sees_anchor = SeesRegisteredAnchor(*map, kf);
    fixed[n] = sees_anchor;
    result.fixed_keyframes += sees_anchor;
    if (sees_anchor) last_a = id;
  }
  // Every way out of an attempt releases B's markers to the ordinary registration checks:
  // a closure is tried once.
  auto refuse = [&](const std::string& reason) {
    ReleaseRegion(map, best, awaiting);
    result.registrations.clear();
    result.reason = reason;
    return result;
  };
  if (result.fixed_keyframes == 0) return refuse("no_anchor_region");
  std::vector<PoseGraphEdge> edges;
  std::set<std::pair<KeyFrameId, KeyFrameId>> inserted;
  AddEssentialEdges(*map, nodes, before, 100, &inserted, &edges);
  WeighScaleByParallax(*map, nodes, &edges);
  PoseGraphOptions graph;
  graph.max_iterations = 100;
  if (!SolvePoseGraph(&values, fixed, edges, graph, &held).usable) return refuse("graph_failed");
  std::map<KeyFrameId, Sim3d> after;
  for (const auto& [id, n] : nodes) after[id] = values[n];
  // Apply, register B, then the joint bundle adjustment; the commit gates of docs/method.md
  // compare the background before and after, and anything short of them restores the map.
  const Map backup = *map;
  const BackgroundFit fit_before = MeasureBackground(camera, *map, first_b);
  ApplyKeyFrameSimilarities(map, before, after);
  ReleaseRegion(map, best, awaiting);
  const std::vector<int> registered = RegisterAnchors(camera, map, options, &result.registrations);
  if (std::find(registered.begin(), registered.end(), best) == registered.end()) {
    *map = backup;
    return refuse("anchor_inconsistent_after_correction");
  }
  GlobalBundleAdjustment(camera, map, bundle);
  const BackgroundFit fit_after = MeasureBackground(camera, *map, first_b);
  const std::string gate = ReanchorGateFailure(fit_before, fit_after, options);
  if (gate == "depth_ratio") {
    *map = backup;
    result.registrations.clear();
    result.reason = gate;
    result.scale_contradicted = true;
    // From the keyframe after A's last view of an anchor (B's first when there is none).
    result.contradicted_from = first_b;
    const auto a = map->keyframes().find(last_a);
    if (a != map->keyframes().end() && std::next(a) != map->keyframes().end())
      result.contradicted_from = std::next(a)->first;
    return result;
  }
  if (!gate.empty()) {
    *map = backup;
    return refuse(gate);
  }
  result.committed = true;
  result.reason = "ok";
  return result;
}

// The awaiting anchor with the most views (-1: none has any); every awaiting anchor's views
// count into `result.observations`.
template <typename View>
int MostObservedAwaiting(const std::map<int, std::vector<View>>& all_views, const std::set<int>& awaiting,
                         IntervalClosureResult* result) {
  int best = -1;
  for (const int id : awaiting) {
    const auto it = all_views.find(id);
    if (it == all_views.end()) continue;
    result->observations += static_cast<int>(it->second.size());
    if (best < 0 || it->second.size() > all_views.at(best).size()) best = id;
  }
  return best;
}

// The first keyframe among an anchor's views.
template <typename View>
KeyFrameId FirstKeyFrame(const std::vector<View>& views) {
  KeyFrameId first = views.front().keyframe;
  for (const View& v : views) first = std::min(first, v.keyframe);
  return first;
}

// The scale around the best-observed awaiting anchor from its views' camera centres in the
// marker frame (resolved views only): `result.evaluated` when its gates pass.
IntervalClosureResult MeasureByCentres(const Camera& camera, const Map& map, const MetricOptions& options,
                                       const std::set<int>& awaiting, KeyFrameId* first_b) {
  IntervalClosureResult result;
  const std::map<int, std::vector<AnchorView>> all_views = AnchorViews(map, nullptr, nullptr);
  const int best = MostObservedAwaiting(all_views, awaiting, &result);
  if (best < 0) {
    result.reason = "no_resolved_view";
    return result;
  }
  const std::vector<AnchorView>& views = all_views.at(best);
  result.marker = best;
  result.keyframes = static_cast<int>(views.size());
  result.translation_m = MarkerTravel(views);
  *first_b = FirstKeyFrame(views);
  if (result.keyframes < options.closure_min_keyframes ||
      result.observations < options.scale_min_observations) {
    result.reason = "too_few_views";
    return result;
  }
  if (result.translation_m < options.scale_min_translation_m) {
    result.reason = "too_little_marker_translation";
    return result;
  }
  const std::optional<Sim3d> fitted = FitSimilarity(views);
  if (!fitted) {
    result.reason = "degenerate_alignment";
    return result;
  }
  result.scale = fitted->scale();
  result.sigma = ScaleSigma(camera, views, *fitted,
                            PooledCornerSigma(views, options.closure_min_corner_sigma_px));
  if (!(result.sigma <= options.closure_max_sigma * result.scale)) {  // a relative uncertainty
    result.reason = "scale_too_uncertain";
    return result;
  }
  result.evaluated = true;
  return result;
}

// The same from the anchor's range and bearing in every view (anchor_ranges.h): for small
// anchors whose views mostly stay IPPE-ambiguous.
IntervalClosureResult MeasureByRanges(const Map& map, const MetricOptions& options, const std::set<int>& awaiting,
                                      KeyFrameId* first_b) {
  IntervalClosureResult result;
  result.method = "ranges";
  const std::map<int, std::vector<AnchorRangeView>> all_views =
      AnchorRangeViews(map, options.closure_min_corner_sigma_px);
  const int best = MostObservedAwaiting(all_views, awaiting, &result);
  if (best < 0) {
    result.reason = "no_view";
    return result;
  }
  const std::vector<AnchorRangeView>& views = all_views.at(best);
  result.marker = best;
  result.keyframes = static_cast<int>(views.size());
  *first_b = FirstKeyFrame(views);
  if (result.keyframes < options.closure_min_keyframes ||
      result.observations < options.scale_min_observations) {
    result.reason = "too_few_views";
    return result;
  }
  const RangeScaleFit fit = FitRangeScale(views);
  result.translation_m = fit.travel_m;
  if (!fit.usable) {
    result.reason = "degenerate_alignment";
    return result;
  }
  if (result.translation_m < options.scale_min_translation_m) {
    result.reason = "too_little_marker_translation";
    return result;
  }
  result.scale = fit.scale;
  result.sigma = fit.sigma;
  if (!(result.sigma <= options.closure_max_sigma * result.scale)) {
    result.reason = "scale_too_uncertain";
    return result;
  }
  result.evaluated = true;
  return result;
}

}  // namespace

IntervalClosureResult TryIntervalClosure(const Camera& camera, Map* map,
                                         const MetricOptions& options,
                                         const LocalBundleOptions& bundle) {
  IntervalClosureResult result;
  result.reason = "no_anchor_awaiting_closure";
  if (!map->metric() || map->scale_contradicted()) return result;  // a contradicted map is left
  const std::set<int> awaiting = AnchorsAwaitingClosure(*map);
  if (awaiting.empty()) return result;
  // The camera centres measure the scale when most of the awaiting anchors' views resolve
  // their flip (a marker seen large enough); otherwise the ranges do.
  int views = 0, resolved = 0;
  for (const auto& [id, kf] : map->keyframes())
    for (const KeyFrameMarker& m : kf.markers)
      if (awaiting.count(m.id) && m.weight >= 1.0 && !m.camera_from_marker.empty()) {
        ++views;
        resolved += m.resolved;
      }
  KeyFrameId first_b;
  result = 2 * resolved >= views ? MeasureByCentres(camera, *map, options, awaiting, &first_b)
                                 : MeasureByRanges(*map, options, awaiting, &first_b);
  if (!result.evaluated) return result;
  const int best = result.marker;
  const double discrepancy = std::abs(result.scale - 1.0);
  result.discrepant = discrepancy > options.reanchor_min_discrepancy &&
                      discrepancy > options.reanchor_min_sigmas * result.sigma;
  if (!result.discrepant || !options.reanchoring) {
    ReleaseRegion(map, best, awaiting);
    result.reason = result.discrepant ? "reanchoring_disabled" : "scale_consistent";
    return result;
  }
  result.attempted = true;
  return Reanchor(camera, map, options, bundle, first_b, best, awaiting, std::move(result));
}

std::string IntervalClosureDetail(const IntervalClosureResult& result) {
  std::ostringstream out;
  out.precision(6);
  out << "anchor " << result.marker << ": " << result.keyframes << " keyframes, "
      << result.observations << " observations" << (result.method.empty() ? "" : " (" + result.method + ")")
      << ", travel " << result.translation_m << " m, scale "
      << result.scale << " +- " << result.sigma << ", " << result.reason;
  if (result.attempted)
    out << ", " << result.region_keyframes << " keyframes corrected, " << result.fixed_keyframes
        << " held at the registered anchors";
  return out.str();
}

}  // namespace monotag
