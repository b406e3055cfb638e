#pragma once
// Tracking one frame against a map (the core of the tracker's per-frame step): map points
// are projected with a predicted pose, matched by projection within an octave-aware window,
// and the pose is refined by pose-only bundle adjustment in rounds that drop chi-square
// outliers (5.991, 2 dof at 95 %), as ORB-SLAM does. The tracker decides what a failure
// means (relocalise, new map); this only reports it.

#include <string>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/map.h"
#include "monotag/core/time.h"
#include "monotag/frontend/orb_extractor.h"
#include "monotag/tracker/tracker_options.h"

namespace monotag {

struct FrameTrackingResult {
  bool ok = false;
  std::string reason;  // "ok", "too_few_matches", "too_few_inliers"
  Rigid3d camera_from_world;
  int matches = 0;
  int inliers = 0;
  std::vector<std::pair<int, MapPointId>> inlier_matches;  // keypoint index -> map point
  std::vector<MapPointId> visible;  // candidates that projected into the image
};

// The octave at which a point seen at `reference_octave` from `reference_distance` should
// be found from `distance` (one octave per factor `scale_factor`, never below the
// extractor's first level `min_octave`).
int PredictedOctave(int reference_octave, double reference_distance, double distance, double scale_factor,
                    int min_octave);

// A frame's features as the keypoints of a keyframe.
std::vector<KeyPointObservation> ToKeyPointObservations(const OrbFeatures& features);
// And back: a keyframe's keypoints as the matcher takes them (descriptors apart).
std::vector<OrbKeypoint> ToOrbKeypoints(const std::vector<KeyPointObservation>& keypoints, double scale_factor);

// Whether a keyframe was made at least `age_s` before `now_ns`; a loaded one (another
// recording's) always was.
inline bool MadeBefore(const KeyFrame& keyframe, TimestampNs now_ns, double age_s) {
  return !keyframe.frame.valid() || NsToSeconds(now_ns - keyframe.timestamp_ns) >= age_s;
}

// The share of a tracking result's inliers that keyframes made `age_s` before `now_ns`
// see: near 1 on a revisit, near 0 where the map is being made.
double RevisitShare(const Map& map, const FrameTrackingResult& tracked, TimestampNs now_ns, double age_s);

// The keyframe that observes the most of a tracking result's inlier points (ties: the
// newest) and how many it observes; an invalid id when none does.
std::pair<KeyFrameId, int> MostSharedKeyFrame(const Map& map, const FrameTrackingResult& tracked);

// `resolved`: the candidates' map points in the same order, when the caller holds them (the
// tracker's cached local map); otherwise each is looked up.
FrameTrackingResult TrackFrame(const Camera& camera, const Map& map, const std::vector<MapPointId>& candidates,
                               const OrbFeatures& features, const Rigid3d& predicted_camera_from_world,
                               const FrameTrackingOptions& options = {},
                               const std::vector<MapPoint*>* resolved = nullptr);

}  // namespace monotag
