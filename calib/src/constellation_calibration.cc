#include "monotag/calib/constellation_calibration.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "monotag/backend/marker_bundle_adjustment.h"
#include "monotag/core/errors.h"

namespace monotag::calib {
namespace {

std::string IdList(const std::vector<int>& ids) {
  std::string text;
  for (int id : ids) text += (text.empty() ? "" : ", ") + std::to_string(id);
  return "{" + text + "}";
}

}  // namespace

ConstellationLayout CalibrateConstellation(const Camera& camera, const std::vector<FrameMarkers>& frames,
                                           const std::map<int, double>& declared_sides,
                                           const ConstellationCalibrationOptions& options) {
  // Only the fixture's markers take part.
  std::vector<FrameMarkers> fixture;
  std::set<int> seen;
  ConstellationLayout layout;
  for (const FrameMarkers& f : frames) {
    FrameMarkers kept{f.frame, f.timestamp_ns, {}};
    for (const AdmittedMarker& m : f.markers) {
      if (!declared_sides.count(m.detection.id)) continue;
      kept.markers.push_back(m);
      if (m.accepted) seen.insert(m.detection.id);
    }
    for (size_t a = 0; a < kept.markers.size(); ++a)
      for (size_t b = a + 1; b < kept.markers.size(); ++b)
        if (kept.markers[a].accepted && kept.markers[b].accepted) {
          const int i = kept.markers[a].detection.id, j = kept.markers[b].detection.id;
          ++layout.pair_views[{std::min(i, j), std::max(i, j)}];
        }
    fixture.push_back(std::move(kept));
  }
  layout.frames = static_cast<int>(frames.size());
  for (const auto& [id, side] : declared_sides)
    if (!seen.count(id)) layout.never_seen.push_back(id);
  if (seen.size() < 2)
    throw ConfigError("calib constellation: " + std::to_string(seen.size()) +
                      " of the fixture's markers were admitted in any frame; a layout needs at least two");

  const MarkerReconstruction reconstruction = ReconstructFromMarkers(camera, fixture, options.reconstruction);
  if (reconstruction.maps.empty())
    throw ConfigError("calib constellation: no two markers were seen together in enough agreeing frames (" +
                      std::to_string(options.reconstruction.min_pair_support) + ")");
  if (reconstruction.maps.size() > 1 || reconstruction.maps[0].world_from_marker.size() < seen.size()) {
    std::string groups;
    std::set<int> connected;
    for (const ReconstructedMap& map : reconstruction.maps) {
      std::vector<int> ids;
      for (const auto& [id, pose] : map.world_from_marker) ids.push_back(id), connected.insert(id);
      groups += (groups.empty() ? "" : ", ") + IdList(ids);
    }
    std::vector<int> alone;
    for (int id : seen)
      if (!connected.count(id)) alone.push_back(id);
    throw ConfigError("calib constellation: the fixture's markers do not connect into one body: groups " + groups +
                      (alone.empty() ? "" : ", and " + IdList(alone) + " seen without an agreeing neighbour") +
                      " (photograph the fixture so that neighbouring markers are seen together)");
  }
  const ReconstructedMap& map = reconstruction.maps[0];
  int origin = options.origin_marker;
  if (origin >= 0 && !map.world_from_marker.count(origin))
    throw ConfigError("calib constellation: origin marker " + std::to_string(origin) + " is not in the layout");
  if (origin < 0) {
    int best = -1;
    for (const auto& [id, count] : map.observations)
      if (count > best) best = count, origin = id;
  }
  layout.origin_marker = origin;
  const Rigid3d body_from_world = map.world_from_marker.at(origin).Inverse();
  for (const auto& [id, world_from_marker] : map.world_from_marker) {
    layout.body_from_marker[id] = body_from_world * world_from_marker;
    layout.side_m[id] = map.side_m.at(id);
  }
  // Per-marker residuals against the final frame poses.
  std::map<int, std::vector<double>> errors;
  for (size_t f = 0; f < fixture.size(); ++f) {
    const FramePoseResult& pose = reconstruction.frames[f];
    if (!pose.valid) continue;
    ++layout.frames_posed;
    const Rigid3d camera_from_world = pose.world_from_camera.Inverse();
    for (const AdmittedMarker& m : fixture[f].markers) {
      const int id = m.detection.id;
      if (std::find(pose.marker_ids.begin(), pose.marker_ids.end(), id) == pose.marker_ids.end()) continue;
      const auto corners = MarkerCornersInMarker(map.side_m.at(id));
      for (int k = 0; k < 4; ++k) {
        const auto pixel = camera.Project(camera_from_world * (map.world_from_marker.at(id) * corners[k]));
        if (pixel) errors[id].push_back((*pixel - m.detection.corners_px[k]).norm());
      }
    }
  }
  for (const auto& [id, pose] : map.world_from_marker) {
    MarkerResidual r;
    r.id = id;
    const std::vector<double>& e = errors[id];
    r.views = static_cast<int>(e.size() / 4);
    double sum = 0.0;
    for (double v : e) sum += v * v, r.max_px = std::max(r.max_px, v);
    r.rms_px = e.empty() ? 0.0 : std::sqrt(sum / e.size());
    layout.residuals.push_back(r);
  }
  return layout;
}

}  // namespace monotag::calib
