#include "monotag/tracker/marker_reconstruction.h"

#include "monotag/core/angles.h"
#include "marker_only/declared_side_check.h"
#include "marker_only/rigid_group_pose.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

namespace monotag {
namespace {


bool Usable(const AdmittedMarker& m) { return m.accepted && m.best() != nullptr; }
bool Resolved(const AdmittedMarker& m) { return Usable(m) && m.ambiguity == MarkerAmbiguity::kResolved; }

Rigid3d AverageRigid(const std::vector<Rigid3d>& poses) {
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector4d q_sum = Eigen::Vector4d::Zero();
  const Eigen::Vector4d reference = poses.front().rotation.coeffs();
  for (const Rigid3d& pose : poses) {
    translation += pose.translation;
    Eigen::Vector4d q = pose.rotation.coeffs();
    if (q.dot(reference) < 0) q = -q;  // q and -q are one rotation
    q_sum += q;
  }
  return Rigid3d(Eigen::Quaterniond(q_sum.normalized()), translation / static_cast<double>(poses.size()));
}

bool Agree(const Rigid3d& a, const Rigid3d& b, const MarkerReconstructionOptions& options) {
  return RotationAngleBetween(a.rotation, b.rotation) * kRadToDeg <= options.pair_agreement_deg &&
         (a.translation - b.translation).norm() <= options.pair_agreement_m;
}

struct PairEdge {
  int a, b;  // a < b
  int support;
  Rigid3d a_from_b;
};

class UnionFind {
 public:
  int Find(int x) {
    if (!parent_.count(x)) parent_[x] = x;
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  bool Union(int a, int b) {
    a = Find(a);
    b = Find(b);
    if (a == b) return false;
    parent_[std::max(a, b)] = std::min(a, b);
    return true;
  }

 private:
  std::map<int, int> parent_;
};

struct FrameEstimate {
  FramePoseResult result;
  std::vector<const AdmittedMarker*> inliers;
  int map_index = -1;  // the map that produced this estimate, -1 for none
};

FrameEstimate EstimateInMap(const Camera& camera, const FrameMarkers& frame, const ReconstructedMap& map, int map_index,
                            const MarkerReconstructionOptions& options) {
  std::vector<const AdmittedMarker*> markers;
  for (const AdmittedMarker& m : frame.markers) markers.push_back(&m);
  GroupPoseOptions group_options;
  group_options.inlier_rms_px = options.inlier_rms_px;
  group_options.max_rms_px = options.max_frame_rms_px;
  const GroupPose pose = EstimateGroupPose(camera, markers, map.world_from_marker, group_options);
  FrameEstimate estimate;
  estimate.map_index = map_index;
  FramePoseResult& r = estimate.result;
  r.map = map_index;
  r.valid = pose.valid;
  r.reason = pose.reason;
  r.world_from_camera = pose.camera_from_group.Inverse();
  r.rms_px = pose.rms_px;
  r.max_marker_rms_px = pose.max_marker_rms_px;
  r.marker_ids = pose.marker_ids;
  for (const AdmittedMarker* m : markers)
    if (m->accepted && std::count(pose.marker_ids.begin(), pose.marker_ids.end(), m->detection.id))
      estimate.inliers.push_back(m);
  return estimate;
}

FrameEstimate EstimateFrame(const Camera& camera, const FrameMarkers& frame, const std::vector<ReconstructedMap>& maps,
                            const MarkerReconstructionOptions& options) {
  FrameEstimate best;
  best.result.reason = std::any_of(frame.markers.begin(), frame.markers.end(), Usable) ? "no_consistent_marker"
                       : frame.markers.empty()                                         ? "no_markers"
                                                                                       : "no_admitted_marker";
  if (maps.empty()) return best;
  for (size_t i = 0; i < maps.size(); ++i) {
    FrameEstimate candidate = EstimateInMap(camera, frame, maps[i], static_cast<int>(i), options);
    // A map whose markers are absent from the frame says nothing; one that had markers but
    // could not use them explains why the frame is invalid.
    const bool informative = candidate.result.reason != "no_markers" && candidate.result.reason != "no_admitted_marker";
    const bool better = candidate.result.valid
                            ? (!best.result.valid || candidate.inliers.size() > best.inliers.size())
                            : (!best.result.valid && informative && best.map_index < 0);
    if (better) best = std::move(candidate);
  }
  return best;
}

// What step 1 gathers: pairwise marker_from_marker samples and per-marker bookkeeping.
struct MarkerSightings {
  std::map<std::pair<int, int>, std::vector<Rigid3d>> samples;
  std::map<int, size_t> first_seen;  // frame index of the first usable sighting
  std::map<int, int> resolved_count;
  std::map<int, double> side_m;
};

// 1. Pairwise samples and per-marker bookkeeping (first sighting, resolved count, side).
MarkerSightings CollectSightings(const std::vector<FrameMarkers>& frames) {
  MarkerSightings sightings;
  auto& [samples, first_seen, resolved_count, side_m] = sightings;
  for (size_t f = 0; f < frames.size(); ++f) {
    std::vector<const AdmittedMarker*> resolved;
    for (const AdmittedMarker& m : frames[f].markers) {
      if (!Usable(m)) continue;
      first_seen.emplace(m.detection.id, f);
      side_m[m.detection.id] = m.side_m;
      if (Resolved(m)) {
        resolved.push_back(&m);
        ++resolved_count[m.detection.id];
      }
    }
    std::sort(resolved.begin(), resolved.end(),
              [](const auto* a, const auto* b) { return a->detection.id < b->detection.id; });
    for (size_t i = 0; i < resolved.size(); ++i) {
      for (size_t j = i + 1; j < resolved.size(); ++j) {
        if (resolved[i]->detection.id == resolved[j]->detection.id) continue;
        samples[{resolved[i]->detection.id, resolved[j]->detection.id}].push_back(
            resolved[i]->best()->camera_from_marker.Inverse() * resolved[j]->best()->camera_from_marker);
      }
    }
  }
  return sightings;
}

// 2. Consensus per pair: the sample most others agree with, averaged over its agreeing ones.
std::vector<PairEdge> ConsensusEdges(const std::map<std::pair<int, int>, std::vector<Rigid3d>>& samples,
                                     const MarkerReconstructionOptions& options) {
  std::vector<PairEdge> edges;
  for (const auto& [pair, list] : samples) {
    size_t best = 0;
    int best_votes = -1;
    for (size_t i = 0; i < list.size(); ++i) {
      int votes = 0;
      for (const Rigid3d& other : list) votes += Agree(list[i], other, options);
      if (votes > best_votes) {
        best_votes = votes;
        best = i;
      }
    }
    std::vector<Rigid3d> inliers;
    for (const Rigid3d& s : list)
      if (Agree(list[best], s, options)) inliers.push_back(s);
    if (static_cast<int>(inliers.size()) >= options.min_pair_support)
      edges.push_back({pair.first, pair.second, static_cast<int>(inliers.size()), AverageRigid(inliers)});
  }
  return edges;
}

using BoardMembership = std::map<int, std::pair<int, Rigid3d>>;  // member -> (board index, board_from_marker)

// A board's layout is exact: its members are joined first, by their declared poses.
BoardMembership AddBoardEdges(const std::vector<RigidMarkerGroup>& boards, const std::map<int, size_t>& first_seen,
                              std::vector<PairEdge>* edges) {
  constexpr int kLayoutSupport = 1 << 30;
  BoardMembership board_of;
  for (size_t b = 0; b < boards.size(); ++b)
    for (const LayoutMarker& m : boards[b].markers) board_of[m.id] = {static_cast<int>(b), m.group_from_marker};
  for (const RigidMarkerGroup& board : boards) {
    std::vector<const LayoutMarker*> seen;
    for (const LayoutMarker& m : board.markers)
      if (first_seen.count(m.id)) seen.push_back(&m);
    std::sort(seen.begin(), seen.end(), [](const auto* x, const auto* y) { return x->id < y->id; });
    for (size_t i = 1; i < seen.size(); ++i)
      edges->push_back({seen[0]->id, seen[i]->id, kLayoutSupport,
                       seen[0]->group_from_marker.Inverse() * seen[i]->group_from_marker});
  }
  return board_of;
}

using MarkerTree = std::map<int, std::vector<std::pair<int, Rigid3d>>>;  // marker -> (neighbour, marker_from_neighbour)

// 3. Maximum spanning tree by support; its components (the maps' marker ids) in the order
// their first marker was first seen.
std::vector<std::vector<int>> SpanningComponents(std::vector<PairEdge> edges, std::map<int, size_t> first_seen,
                                                 MarkerTree* tree_out) {
  MarkerTree& tree = *tree_out;
  std::stable_sort(edges.begin(), edges.end(), [](const PairEdge& x, const PairEdge& y) { return x.support > y.support; });
  UnionFind components;
  for (const auto& [id, f] : first_seen) components.Find(id);
  for (const PairEdge& e : edges) {
    if (!components.Union(e.a, e.b)) continue;
    tree[e.a].push_back({e.b, e.a_from_b});
    tree[e.b].push_back({e.a, e.a_from_b.Inverse()});
  }
  std::map<int, std::vector<int>> members;
  for (const auto& [id, f] : first_seen) members[components.Find(id)].push_back(id);
  std::vector<std::vector<int>> groups;
  for (auto& [root, ids] : members) groups.push_back(ids);
  // Maps are numbered in the order their first marker was first seen.
  std::sort(groups.begin(), groups.end(), [&](const auto& a, const auto& b) {
    auto first = [&](const std::vector<int>& ids) {
      size_t f = SIZE_MAX;
      for (int id : ids) f = std::min(f, first_seen[id]);
      return f;
    };
    return first(a) < first(b);
  });
  return groups;
}

// 4. Initial layout of one group by walking the tree from its best-observed marker.
ReconstructedMap InitialLayout(const std::vector<int>& ids, MarkerTree& tree, MarkerSightings& sightings,
                               int map_index) {
  std::map<int, int>& resolved_count = sightings.resolved_count;
  ReconstructedMap map;
  map.map_id = "map_" + std::to_string(map_index);
  map.root_marker = ids.front();
  for (int id : ids)
    if (resolved_count[id] > resolved_count[map.root_marker]) map.root_marker = id;
  std::vector<int> queue = {map.root_marker};
  map.world_from_marker[map.root_marker] = Rigid3d();
  for (size_t q = 0; q < queue.size(); ++q) {
    const int id = queue[q];
    auto neighbours = tree[id];
    std::sort(neighbours.begin(), neighbours.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    for (const auto& [next, id_from_next] : neighbours) {
      if (map.world_from_marker.count(next)) continue;
      map.world_from_marker[next] = map.world_from_marker[id] * id_from_next;
      queue.push_back(next);
    }
  }
  for (int id : ids) map.side_m[id] = sightings.side_m[id];
  return map;
}

// 5. Initial camera poses, then one bundle adjustment over all maps (roots fixed).
void AdjustLayout(const Camera& camera, const std::vector<FrameMarkers>& frames,
                  const MarkerReconstructionOptions& options, const BoardMembership& board_of,
                  MarkerReconstruction* reconstruction) {
  MarkerReconstruction& out = *reconstruction;
  std::vector<FrameEstimate> initial;
  initial.reserve(frames.size());
  for (const FrameMarkers& frame : frames) initial.push_back(EstimateFrame(camera, frame, out.maps, options));
  // Parameter slots: one per plain marker, one per board (its members keep their layout).
  std::map<int, int> marker_slot;
  std::map<int, int> board_slot;  // board index -> slot
  std::vector<Rigid3d> world_from_marker;  // per slot: world_from_marker or world_from_board
  std::vector<double> sides;
  std::vector<bool> marker_fixed;
  for (const ReconstructedMap& map : out.maps) {
    for (const auto& [id, pose] : map.world_from_marker) {
      const auto board = board_of.find(id);
      if (board == board_of.end()) {
        marker_slot[id] = static_cast<int>(world_from_marker.size());
        world_from_marker.push_back(pose);
        sides.push_back(map.side_m.at(id));
        marker_fixed.push_back(id == map.root_marker);
        continue;
      }
      auto [it, inserted] = board_slot.emplace(board->second.first, static_cast<int>(world_from_marker.size()));
      if (inserted) {
        world_from_marker.push_back(pose * board->second.second.Inverse());
        sides.push_back(map.side_m.at(id));
        marker_fixed.push_back(false);
      }
      marker_slot[id] = it->second;
      if (id == map.root_marker) marker_fixed[it->second] = true;
    }
  }
  std::vector<Rigid3d> camera_from_world;
  std::vector<MarkerCornerObservation> observations;
  for (const FrameEstimate& e : initial) {
    if (!e.result.valid) continue;
    const int slot = static_cast<int>(camera_from_world.size());
    camera_from_world.push_back(e.result.world_from_camera.Inverse());
    for (const AdmittedMarker* m : e.inliers) {
      MarkerCornerObservation o;
      o.camera = slot;
      o.marker = marker_slot.at(m->detection.id);
      o.corners_px = m->detection.corners_px;
      if (const auto board = board_of.find(m->detection.id); board != board_of.end()) {
        o.slot_from_marker = board->second.second;
        o.member_side_m = m->side_m;
      }
      observations.push_back(o);
    }
  }
  if (!observations.empty()) {
    out.bundle = SolveMarkerBundle(camera, &camera_from_world, &world_from_marker, sides,
                                   std::vector<bool>(camera_from_world.size(), false), marker_fixed, observations,
                                   options.bundle);
    if (out.bundle.usable) {
      for (ReconstructedMap& map : out.maps) {
        for (auto& [id, pose] : map.world_from_marker) {
          const auto board = board_of.find(id);
          pose = world_from_marker[marker_slot.at(id)] *
                 (board == board_of.end() ? Rigid3d() : board->second.second);
        }
      }
      ++out.map_revision;
      out.events.push_back({EventType::kMarkerLayoutBa, -1, 0, "", out.bundle.brief});
    }
  }
}

// Whether a pose resting on one marker is that marker's other flip's story: it jumps from
// the last pose of its map (`last`, `frames_since` frames ago) by more than
// subset_veto_jump_m a frame, while another of the marker's hypotheses lands far nearer the
// last pose. A flip the front end resolved wrongly moves a far camera by metres.
bool FlipSwitch(const FrameMarkers& frame, const FramePoseResult& pose, const ReconstructedMap& map,
                const FramePoseResult& last, int64_t frames_since, const MarkerReconstructionOptions& options) {
  if (pose.marker_ids.size() != 1 || frames_since < 1) return false;
  const auto marker = std::find_if(frame.markers.begin(), frame.markers.end(),
                                   [&](const AdmittedMarker& m) { return m.detection.id == pose.marker_ids[0]; });
  if (marker == frame.markers.end() || marker->hypotheses.size() < 2) return false;
  const Rigid3d& world_from_marker = map.world_from_marker.at(marker->detection.id);
  const double allowed = options.subset_veto_jump_m * static_cast<double>(frames_since);
  const Eigen::Vector3d& before = last.world_from_camera.translation;
  const double jump = (pose.world_from_camera.translation - before).norm();
  if (jump <= allowed) return false;
  // A small marker's own pose is noisy by centimetres: the other flip need only land four
  // times nearer than this one.
  return std::any_of(marker->hypotheses.begin(), marker->hypotheses.end(), [&](const MarkerPoseHypothesis& h) {
    const Eigen::Vector3d centre = (world_from_marker * h.camera_from_marker.Inverse()).translation;
    return (centre - before).norm() < 0.25 * jump;
  });
}

// 6. Final per-frame poses against the refined layout, each checked against the frame
// before it for a subset switch, and a one-marker pose against its map's last one for a
// flip switch.
void FinalPoses(const Camera& camera, const std::vector<FrameMarkers>& frames,
                const MarkerReconstructionOptions& options, MarkerReconstruction* reconstruction) {
  MarkerReconstruction& out = *reconstruction;
  std::map<int, std::pair<size_t, int64_t>> last_of_map;  // map -> (index in out.frames, frame)
  for (const FrameMarkers& frame : frames) {
    FrameEstimate e = EstimateFrame(camera, frame, out.maps, options);
    if (e.result.valid) {
      const auto last = last_of_map.find(e.result.map);
      if (last != last_of_map.end() &&
          FlipSwitch(frame, e.result, out.maps[e.result.map], out.frames[last->second.first],
                     frame.frame - last->second.second, options)) {
        e.result.valid = false;
        e.result.reason = "flip_switch_veto";
      }
    }
    const FramePoseResult* previous = out.frames.empty() ? nullptr : &out.frames.back();
    if (e.result.valid && previous && previous->valid && previous->map == e.result.map) {
      const ReconstructedMap& map = out.maps[e.result.map];
      const int visible = static_cast<int>(std::count_if(frame.markers.begin(), frame.markers.end(), [&](const auto& m) {
        return m.accepted && map.world_from_marker.count(m.detection.id);
      }));
      const int unexplained = visible - static_cast<int>(e.result.marker_ids.size());
      const double jump =
          (e.result.world_from_camera.translation - previous->world_from_camera.translation).norm();
      if (visible >= 3 && unexplained >= options.subset_veto_min_unexplained && jump > options.subset_veto_jump_m) {
        e.result.valid = false;
        e.result.reason = "subset_switch_veto";
      }
    }
    if (e.result.valid) {
      for (int id : e.result.marker_ids) ++out.maps[e.result.map].observations[id];
      last_of_map[e.result.map] = {out.frames.size(), frame.frame};
    }
    out.frames.push_back(e.result);
  }
}

}  // namespace

MarkerReconstruction ReconstructFromMarkers(const Camera& camera, const std::vector<FrameMarkers>& frames_in,
                                            const MarkerReconstructionOptions& options,
                                            const std::vector<RigidMarkerGroup>& boards) {
  MarkerReconstruction out;
  DeclaredSideCheck sides = CheckDeclaredSides(frames_in, options.max_side_disagreement);
  out.side_contradictions = std::move(sides.contradictions);
  out.events = std::move(sides.events);
  // Left-out markers stay in the frames as rejected detections, never as evidence.
  std::vector<FrameMarkers> without_refused;
  if (!sides.refused.empty()) {
    without_refused = frames_in;
    for (FrameMarkers& frame : without_refused)
      for (AdmittedMarker& m : frame.markers)
        if (sides.refused.count(m.detection.id)) {
          m.accepted = false;
          m.reason = "side_contradicted";
        }
  }
  const std::vector<FrameMarkers>& frames = sides.refused.empty() ? frames_in : without_refused;
  MarkerSightings sightings = CollectSightings(frames);
  std::vector<PairEdge> edges = ConsensusEdges(sightings.samples, options);
  const BoardMembership board_of = AddBoardEdges(boards, sightings.first_seen, &edges);
  MarkerTree tree;
  for (const std::vector<int>& ids : SpanningComponents(edges, sightings.first_seen, &tree)) {
    ReconstructedMap map = InitialLayout(ids, tree, sightings, static_cast<int>(out.maps.size()));
    const size_t first = sightings.first_seen[ids.front()];
    out.events.push_back({EventType::kNewMap, frames[first].frame, frames[first].timestamp_ns, map.map_id,
                          std::to_string(ids.size()) + " markers, root " + std::to_string(map.root_marker)});
    out.maps.push_back(std::move(map));
  }
  AdjustLayout(camera, frames, options, board_of, &out);
  FinalPoses(camera, frames, options, &out);
  return out;
}

}  // namespace monotag
