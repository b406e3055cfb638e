#pragma once
// Per-frame wrist constellation poses (docs/method.md, "Wrists"): every admitted corner of a
// constellation's markers solves one camera_from_body through the declared layout (joint
// PnP over the markers' IPPE branches, then a pose-only refinement). A single marker gives
// a pose only when its branch is resolved; markers whose corners the layout cannot explain
// are left out. Wrist markers are dynamic: they never become static anchors and are kept
// out of ORB extraction (their quads are masked). world_from_body is composed later, from a
// valid metric camera pose of the same frame.

#include <string>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/rigid3.h"
#include "monotag/core/time.h"
#include "monotag/frontend/marker_admission.h"
#include "monotag/frontend/marker_config.h"

namespace monotag {

struct WristMeasurement {
  std::string name;  // the constellation's
  bool valid = false;
  // Why not: "not_seen" (no marker of it detected), "no_accepted_marker", or the group
  // pose's reason (an unresolved single marker, corners the layout does not explain).
  std::string reason = "not_seen";
  Rigid3d camera_from_body;
  std::vector<int> marker_ids;  // the markers that carry the pose
  double rms_px = 0.0;          // corner RMS over them
  // "measured": by this frame's markers alone; "short-gap-reevaluated": a single marker
  // whose IPPE branch a measured pose of a nearby frame picked (ReevaluateShortGaps).
  std::string source;
};

struct WristOptions {
  double max_rms_px = 2.5;  // the pose must explain its markers' corners this well
  // Short-gap re-evaluation: a measured pose at most this far in time picks a single
  // unresolved marker's branch when that branch's rotation is within max_branch_angle_deg
  // of it and the other branch at least branch_margin times as far.
  double short_gap_s = 0.15;
  double max_branch_angle_deg = 15.0;
  double branch_margin = 2.0;
};

// One measurement per constellation, in `constellations` order, from the frame's admitted
// markers (any role: only the constellation's ids are used).
std::vector<WristMeasurement> MeasureWrists(const Camera& camera, const std::vector<AdmittedMarker>& markers,
                                            const std::vector<RigidMarkerGroup>& constellations,
                                            const WristOptions& options = {});

// One constellation over the whole run, in frame order: each frame's time, admitted
// markers and measurement (changed in place).
struct WristSequence {
  std::vector<TimestampNs> times;
  std::vector<std::vector<const AdmittedMarker*>> markers;
  std::vector<WristMeasurement*> measurements;
};

// The offline pass: frames whose only accepted marker of `group` is unresolved get the
// IPPE branch that agrees with the nearest measured pose (source "measured" only, never a
// re-evaluated one) within short_gap_s, when the choice is clear. Nothing is filled where
// the markers are not seen. Returns the number of frames re-evaluated.
int ReevaluateShortGaps(const RigidMarkerGroup& group, const WristSequence& sequence, const WristOptions& options = {});

}  // namespace monotag
