#pragma once
// Interval metric consistency (docs/method.md). An anchor B first seen apart from every
// registered anchor of a metric map was reached through a marker-free stretch, where the
// visual scale may have drifted; registering B at once would bury that drift in the
// marker factors. B is therefore held until its own views measure the map's scale around
// it (marker-measured camera travel against map travel, with a standard deviation from
// the corner noise). A scale that differs from 1 by more than 3 % and 3 sigma is corrected
// over the interval A -> B by a Sim(3) essential graph (region A, the keyframes that see
// registered anchors, fixed; the B-region keyframes held at the measured scale; each
// edge's relative scale weighted by its shared points and squared parallax, so that the
// correction lands where the visual scale was weakly observed and drifted), then a
// joint bundle adjustment, committed only if B registers consistently and the commit gates
// hold (B-region depth ratio, positive depth, background reprojection RMS); otherwise the
// map is restored. B's markers are then released to registration, unless the discrepancy
// is beyond any correction: then the stretch's scale is contradicted instead.

#include <string>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/map.h"
#include "slam/local_mapping.h"
#include "metric/marker_tracking.h"

namespace monotag {

struct IntervalClosureResult {
  bool evaluated = false;   // the closure gates passed: `scale` and `sigma` are measured
  bool discrepant = false;  // beyond 3 % and 3 sigma
  bool attempted = false;   // discrepant with re-anchoring enabled: the correction was tried
  bool committed = false;
  std::string reason;
  std::string method;       // empty: the views' camera centres; "ranges": anchor_ranges.h
  int marker = -1;
  int keyframes = 0, observations = 0;
  double translation_m = 0.0;  // the largest marker-measured travel between B's views
  double scale = 1.0;          // metres per map unit around B
  double sigma = 0.0;
  int region_keyframes = 0, fixed_keyframes = 0;
  std::vector<std::string> registrations;  // anchors registered by the commit check
  // The discrepancy is beyond any correction (the depth-ratio gate refused it): the map's
  // scale is wrong from the first keyframe after A's last anchor view on. B stays unreleased.
  bool scale_contradicted = false;
  KeyFrameId contradicted_from;
};

// Evaluates the best-observed anchor awaiting closure, if any (the tracker calls it after
// every keyframe of a metric map, before registering anchors). `bundle` configures the
// joint bundle adjustment of a correction.
IntervalClosureResult TryIntervalClosure(const Camera& camera, Map* map,
                                         const MetricOptions& options,
                                         const LocalBundleOptions& bundle);

// What the commit gates compare: the ORB observations of every keyframe, their fraction in
// front of the camera and their reprojection RMS, and the median depth of the points the
// B region sees (its ratio after / before bounds the correction).
struct BackgroundFit {
  int observations = 0;
  double positive_fraction = 1.0;
  double rms_px = 0.0;
  double region_median_depth = 0.0;
};

// The first commit gate a correction fails ("depth_ratio", "negative_depth",
// "background_rms"), or empty when it passes them all.
std::string ReanchorGateFailure(const BackgroundFit& before, const BackgroundFit& after,
                                const MetricOptions& options);

// One line for events.jsonl: the anchor, its views, the scale with its sigma, the decision.
std::string IntervalClosureDetail(const IntervalClosureResult& result);

}  // namespace monotag
