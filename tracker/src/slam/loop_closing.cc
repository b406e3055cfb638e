#include "slam/loop_closing.h"

#include <cmath>
#include <limits>
#include <random>
#include <set>

#include "monotag/backend/pose_graph.h"
#include "monotag/core/alignment.h"
#include "monotag/frontend/orb_matcher.h"
#include "slam/frame_tracker.h"
#include "slam/map_correction.h"

namespace monotag {
namespace {

constexpr double kInlierChi2 = 9.21;  // 2 dof at 99 %

struct PointPair {
  MapPointId current, loop;
  Eigen::Vector3d in_current, in_loop;  // camera coordinates in each keyframe
  Eigen::Vector2d pixel_current, pixel_loop;
  double sigma2_current, sigma2_loop;
};

double Chi2(const Camera& camera, const Eigen::Vector3d& in_camera, const Eigen::Vector2d& pixel, double sigma2) {
  if (in_camera.z() <= 0) return std::numeric_limits<double>::infinity();
  const auto projected = camera.Project(in_camera);
  if (!projected) return std::numeric_limits<double>::infinity();
  return (*projected - pixel).squaredNorm() / sigma2;
}

int CountInliers(const Camera& camera, const Sim3d& current_from_loop, const std::vector<PointPair>& pairs,
                 std::vector<bool>* inlier) {
  const Sim3d loop_from_current = current_from_loop.Inverse();
  int count = 0;
  inlier->assign(pairs.size(), false);
  for (size_t i = 0; i < pairs.size(); ++i) {
    const PointPair& p = pairs[i];
    (*inlier)[i] = Chi2(camera, current_from_loop * p.in_loop, p.pixel_current, p.sigma2_current) <= kInlierChi2 &&
                   Chi2(camera, loop_from_current * p.in_current, p.pixel_loop, p.sigma2_loop) <= kInlierChi2;
    count += (*inlier)[i];
  }
  return count;
}

double Sigma2(int octave) { return std::pow(1.44, octave); }  // (1.2^octave)^2

// A similarity as the rigid pose it means in world units: camera units shrink by its scale.
Rigid3d RigidOf(const Sim3d& camera_from_world) {
  return Rigid3d(camera_from_world.rotation, camera_from_world.translation / camera_from_world.scale());
}

}  // namespace

LoopResult VerifyPlace(const Camera& camera, const Map& current_map, KeyFrameId keyframe, const Map& candidate_map,
                       KeyFrameId candidate, bool estimate_scale, const LoopOptions& options) {
  LoopResult result;
  result.keyframe = keyframe;
  result.loop_keyframe = candidate;
  const KeyFrame& current = current_map.keyframe(keyframe);
  const KeyFrame& loop = candidate_map.keyframe(candidate);
  const std::vector<OrbDescriptor> descriptors = KeyPointDescriptors(current);
  std::vector<int> current_keypoints, loop_keypoints;
  std::vector<OrbDescriptor> current_descriptors, loop_descriptors;
  for (size_t i = 0; i < current.keypoints.size(); ++i)
    if (current.point_of_keypoint[i].valid()) {
      current_keypoints.push_back(static_cast<int>(i));
      current_descriptors.push_back(current.keypoints[i].descriptor);
    }
  for (size_t i = 0; i < loop.keypoints.size(); ++i)
    if (loop.point_of_keypoint[i].valid()) {
      loop_keypoints.push_back(static_cast<int>(i));
      loop_descriptors.push_back(loop.keypoints[i].descriptor);
    }
  const std::vector<DescriptorMatch> matches = MatchBruteForce(current_descriptors, loop_descriptors);
  result.matches = static_cast<int>(matches.size());
  if (result.matches < options.min_matches) {
    result.reason = "few_matches";
    return result;
  }
  std::vector<PointPair> pairs;
  for (const DescriptorMatch& m : matches) {
    const KeyPointObservation& kc = current.keypoints[current_keypoints[m.first]];
    const KeyPointObservation& kl = loop.keypoints[loop_keypoints[m.second]];
    const MapPointId pc = current.point_of_keypoint[current_keypoints[m.first]];
    const MapPointId pl = loop.point_of_keypoint[loop_keypoints[m.second]];
    pairs.push_back({pc, pl, current.camera_from_world * current_map.map_point(pc).position_world,
                     loop.camera_from_world * candidate_map.map_point(pl).position_world, kc.pixel, kl.pixel,
                     Sigma2(kc.octave), Sigma2(kl.octave)});
  }
  // Seeded RANSAC over minimal 3-point similarities (rigid between metric maps).
  std::mt19937 rng(static_cast<uint32_t>(keyframe.value() * 7919 + candidate.value()));
  Sim3d best;
  int best_inliers = 0;
  std::vector<bool> inlier;
  for (int iteration = 0; iteration < options.ransac_iterations; ++iteration) {
    int a = static_cast<int>(rng() % pairs.size()), b = static_cast<int>(rng() % pairs.size()),
        c = static_cast<int>(rng() % pairs.size());
    if (a == b || b == c || a == c) continue;
    const auto model = AlignUmeyama({pairs[a].in_loop, pairs[b].in_loop, pairs[c].in_loop},
                                    {pairs[a].in_current, pairs[b].in_current, pairs[c].in_current}, estimate_scale);
    if (!model) continue;
    const int count = CountInliers(camera, *model, pairs, &inlier);
    if (count > best_inliers) best_inliers = count, best = *model;
  }
  result.inliers = best_inliers;
  if (best_inliers < options.min_inliers) {
    result.reason = "few_inliers";
    return result;
  }
  // Refit on every inlier, then count again.
  CountInliers(camera, best, pairs, &inlier);
  std::vector<Eigen::Vector3d> source, target;
  for (size_t i = 0; i < pairs.size(); ++i)
    if (inlier[i]) source.push_back(pairs[i].in_loop), target.push_back(pairs[i].in_current);
  if (const auto refined = AlignUmeyama(source, target, estimate_scale)) {
    std::vector<bool> refined_inlier;
    if (CountInliers(camera, *refined, pairs, &refined_inlier) >= best_inliers) best = *refined, inlier = refined_inlier;
  }
  result.inliers = static_cast<int>(std::count(inlier.begin(), inlier.end(), true));
  if (result.inliers < options.min_inliers) {
    result.reason = "few_inliers";
    return result;
  }
  // Guided check: the loop keyframe's neighbourhood projected into the current keyframe
  // from its corrected pose must find its keypoints.
  const Rigid3d corrected = RigidOf(best * Sim3d(loop.camera_from_world));
  std::set<MapPointId> neighbourhood;
  std::vector<KeyFrameId> loop_side = {candidate};
  for (const KeyFrameId k : candidate_map.CovisibleKeyFrames(candidate)) loop_side.push_back(k);
  for (const KeyFrameId k : loop_side)
    for (const MapPointId p : candidate_map.keyframe(k).point_of_keypoint)
      if (p.valid()) neighbourhood.insert(p);
  std::vector<ProjectedPoint> projected;
  std::vector<MapPointId> projected_ids;
  for (const MapPointId p : neighbourhood) {
    const MapPoint& point = candidate_map.map_point(p);
    const Eigen::Vector3d in_camera = corrected * point.position_world;
    if (in_camera.z() <= 0) continue;
    const auto pixel = camera.Project(in_camera);
    if (!pixel || !camera.IsInImage(*pixel)) continue;
    const auto& [first_keyframe, first_index] = *point.observations.begin();
    projected.push_back({*pixel, candidate_map.keyframe(first_keyframe).keypoints[first_index].octave, point.descriptor});
    projected_ids.push_back(p);
  }
  const std::vector<OrbKeypoint> keypoints = ToOrbKeypoints(current.keypoints, 1.2);
  ProjectionMatchOptions projection;
  projection.octave_tolerance = 2;
  const std::vector<DescriptorMatch> guided = MatchByProjection(keypoints, descriptors, projected, projection);
  result.projection_matches = static_cast<int>(guided.size());
  if (result.projection_matches < options.min_projection_matches) {
    result.reason = "few_projection_matches";
    return result;
  }
  result.accepted = true;
  result.reason = "ok";
  result.current_from_loop = best;
  for (size_t i = 0; i < pairs.size(); ++i)
    if (inlier[i]) result.fused.push_back({pairs[i].current, pairs[i].loop});
  for (const DescriptorMatch& m : guided) result.projected.push_back({m.second, projected_ids[m.first]});
  return result;
}

std::vector<std::pair<KeyFrameId, int>> PlaceCandidates(const Map& map, KeyFrameId keyframe,
                                                        const KeyFrameIndex& own_index,
                                                        const KeyFrameIndex& candidate_index,
                                                        const std::set<KeyFrameId>& excluded,
                                                        const LoopOptions& options, size_t limit) {
  const KeyFrame& current = map.keyframe(keyframe);
  const std::vector<OrbDescriptor> descriptors = KeyPointDescriptors(current);
  // As in ORB-SLAM, a candidate must look at least as similar as the least similar keyframe
  // the current one shares a good number of points with.
  const std::map<KeyFrameId, double> own_scores = own_index.Scores(descriptors);
  const std::map<KeyFrameId, double> scores =
      &own_index == &candidate_index ? own_scores : candidate_index.Scores(descriptors);
  double threshold = std::numeric_limits<double>::infinity();
  for (const auto& [other, weight] : current.covisibility) {
    if (weight < options.place_reference_weight) continue;
    const auto it = own_scores.find(other);
    threshold = std::min(threshold, it == own_scores.end() ? 0.0 : it->second);
  }
  std::vector<std::pair<KeyFrameId, int>> candidates;
  for (const auto& [k, score] : scores)
    if (!excluded.count(k) && score >= options.place_score_ratio * threshold)
      candidates.push_back({k, static_cast<int>(std::lround(score))});
  std::stable_sort(candidates.begin(), candidates.end(), [](const auto& x, const auto& y) { return x.second > y.second; });
  if (candidates.size() > limit) candidates.resize(limit);
  return candidates;
}

LoopResult DetectLoop(const Camera& camera, const Map& map, KeyFrameId keyframe, const KeyFrameIndex& index,
                      const LoopOptions& options, LoopConsistency* consistency) {
  LoopResult result;
  result.keyframe = keyframe;
  result.reason = "no_candidate";
  const KeyFrame& current = map.keyframe(keyframe);
  std::set<KeyFrameId> excluded = {keyframe};
  for (const auto& [other, weight] : current.covisibility) excluded.insert(other);
  for (const auto& [id, kf] : map.keyframes())
    if (id.value() + options.min_keyframe_gap > keyframe.value()) excluded.insert(id);
  std::vector<std::pair<KeyFrameId, int>> candidates = consistency->Filter(
      map, PlaceCandidates(map, keyframe, index, index, excluded, options, std::numeric_limits<size_t>::max()),
      options.min_consistency, options.consistency_group_weight);
  if (static_cast<int>(candidates.size()) > options.max_candidates) candidates.resize(options.max_candidates);
  bool first = true;
  for (const auto& [candidate, votes] : candidates) {
    LoopResult verified = VerifyPlace(camera, map, keyframe, map, candidate, !map.metric(), options);
    verified.votes = votes;
    // The best-voted candidate's evidence is reported unless a later one is accepted.
    if (verified.accepted) return verified;
    if (first) result = verified;
    first = false;
  }
  return result;
}

LoopCorrection CloseLoop(Map* map, const LoopResult& loop, const LoopOptions& options) {
  LoopCorrection correction;
  const KeyFrameId current = loop.keyframe;
  const Rigid3d current_before = map->keyframe(current).camera_from_world;
  const Sim3d current_corrected = loop.current_from_loop * Sim3d(map->keyframe(loop.loop_keyframe).camera_from_world);
  // The current window moves rigidly (with the loop's scale) onto the loop.
  std::set<KeyFrameId> window = {current};
  for (const KeyFrameId k : map->CovisibleKeyFrames(current)) window.insert(k);
  std::map<KeyFrameId, Sim3d> uncorrected, initial;
  for (const auto& [id, kf] : map->keyframes()) uncorrected[id] = initial[id] = Sim3d(kf.camera_from_world);
  for (const KeyFrameId k : window)
    initial[k] = Sim3d(map->keyframe(k).camera_from_world * current_before.Inverse()) * current_corrected;
  std::map<KeyFrameId, std::set<KeyFrameId>> covisible_before;
  for (const KeyFrameId k : window)
    for (const auto& [other, weight] : map->keyframe(k).covisibility) covisible_before[k].insert(other);

  // Window points follow the first window keyframe that sees them.
  std::set<MapPointId> moved;
  for (const KeyFrameId k : window)
    for (const MapPointId p : map->keyframe(k).point_of_keypoint) {
      if (!p.valid() || !moved.insert(p).second) continue;
      Eigen::Vector3d& x = map->mutable_map_point(p).position_world;
      x = initial[k].Inverse() * (uncorrected[k] * x);
    }
  // Fuse the duplicates the loop revealed.
  for (const auto& [from, to] : loop.fused)
    if (map->HasMapPoint(from) && map->HasMapPoint(to) && from != to) {
      map->ReplaceMapPoint(from, to);
      ++correction.fused;
    }
  for (const auto& [index, to] : loop.projected) {
    if (!map->HasMapPoint(to) || map->map_point(to).observations.count(current)) continue;
    const MapPointId existing = map->keyframe(current).point_of_keypoint[index];
    if (!existing.valid()) {
      map->AddObservation(current, index, to);
    } else if (existing != to) {
      map->ReplaceMapPoint(existing, to);
    }
    ++correction.fused;
  }
  map->mutable_keyframe(current).loop_edges.insert(loop.loop_keyframe);
  map->mutable_keyframe(loop.loop_keyframe).loop_edges.insert(current);
  for (const KeyFrameId k : window) map->UpdateConnections(k);
  map->UpdateConnections(loop.loop_keyframe);

  // Essential graph: loop connections (new covisibility across the loop, measured with the
  // corrected window) first, then spanning tree, loop edges and strong covisibility
  // (measured before the correction).
  const std::map<KeyFrameId, int> node = KeyFrameNodes(*map);
  std::vector<PoseGraphEdge> edges;
  std::set<std::pair<KeyFrameId, KeyFrameId>> inserted;
  for (const KeyFrameId k : window)
    for (const auto& [other, weight] : map->keyframe(k).covisibility) {
      if (window.count(other) || covisible_before[k].count(other)) continue;
      const auto key = std::minmax(k, other);
      if (inserted.insert({key.first, key.second}).second)
        edges.push_back({node.at(k), node.at(other), initial[k] * uncorrected[other].Inverse(), 1.0});
    }
  // The new loop edge itself, from the corrected window.
  const auto loop_key = std::minmax(current, loop.loop_keyframe);
  if (inserted.insert({loop_key.first, loop_key.second}).second)
    edges.push_back({node.at(current), node.at(loop.loop_keyframe),
                     initial[current] * uncorrected[loop.loop_keyframe].Inverse(), 1.0});
  AddEssentialEdges(*map, node, uncorrected, options.covisibility_edge_weight, &inserted, &edges);
  std::vector<Sim3d> nodes;
  for (const auto& [id, index] : node) nodes.push_back(initial[id]);
  std::vector<bool> fixed(nodes.size(), false);
  fixed[node.at(loop.loop_keyframe)] = true;
  fixed[0] = true;  // the map's gauge
  PoseGraphOptions graph;
  graph.fix_scale = map->metric();
  if (!SolvePoseGraph(&nodes, fixed, edges, graph).usable) {
    for (const auto& [id, index] : node) nodes[index] = initial[id];
  }
  correction.edges = static_cast<int>(edges.size());
  std::map<KeyFrameId, Sim3d> after;
  for (const auto& [id, index] : node) after[id] = nodes[index];
  ApplyKeyFrameSimilarities(map, initial, after);
  correction.window = static_cast<int>(window.size());
  correction.scale = current_corrected.scale();
  correction.translation_m =
      (map->keyframe(current).camera_from_world.Inverse().translation - current_before.Inverse().translation).norm();
  return correction;
}

}  // namespace monotag
