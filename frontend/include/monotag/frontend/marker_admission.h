#pragma once
// Admission of a planar marker observation (docs/method.md): quality gates, both
// positive-depth IPPE pose hypotheses, the ambiguity rule, and the pose covariance.
// Every decision carries a reason string that ends up in frames.jsonl.

#include <map>
#include <string>
#include <vector>

#include "monotag/core/camera.h"
#include "monotag/core/option_list.h"
#include "monotag/core/image.h"
#include "monotag/core/rigid3.h"
#include "monotag/core/time.h"
#include "monotag/frontend/marker_detector.h"

namespace monotag {

enum class MarkerAmbiguity { kResolved, kUnresolved, kAssistOnly };
const char* MarkerAmbiguityName(MarkerAmbiguity ambiguity);

struct MarkerPoseHypothesis {
  Rigid3d camera_from_marker;
  double rms_px = 0.0;  // corner reprojection RMS through the full camera model
};

struct AdmissionOptions {
  double border_margin_px = 3.0;
  double min_side_px = 12.0;
  double min_area_px2 = 150.0;
  double max_incidence_deg = 75.0;
  double min_contrast = 25.0;       // grey levels between quiet zone and black border
  double max_corner_rms_px = 2.5;   // a pose is accepted at corner RMS <= 2.5 px
  // Unresolved: the two solutions differ by > 5 deg or > 20 mm in camera centre while their
  // corner RMS differ by < 0.5 px.
  double ambiguity_angle_deg = 5.0;
  double ambiguity_centre_m = 0.02;
  double ambiguity_rms_px = 0.5;
  double corner_sigma_px = 0.5;     // for the covariance
  int cells = 6;                    // cells across a marker incl. border (contrast sampling)
};

// Config section `admission`: the quality gates and the IPPE ambiguity test.
template <typename V>
void DeclareFields(V& v, AdmissionOptions& o) {
  v.Field("border_margin_px", o.border_margin_px, AtLeast(0), "px",
          "corners closer to the image border are refused (border)");
  v.Field("min_side_px", o.min_side_px, AtLeast(0), "px", "shortest marker side admitted (too_small)");
  v.Field("min_area_px2", o.min_area_px2, AtLeast(0), "px^2", "smallest projected marker area admitted (too_small)");
  v.Field("max_incidence_deg", o.max_incidence_deg, Between(0, 90), "deg",
          "steepest view of the marker plane admitted (incidence)");
  v.Field("min_contrast", o.min_contrast, Between(0, 255), "grey levels",
          "quiet zone minus black border, at least (contrast)");
  v.Field("max_corner_rms_px", o.max_corner_rms_px, Positive(), "px",
          "corner RMS of the best pose hypothesis, at most (corner_rms)");
  v.Field("ambiguity_angle_deg", o.ambiguity_angle_deg, AtLeast(0), "deg",
          "IPPE branches differing by more are ambiguous ...");
  v.Field("ambiguity_centre_m", o.ambiguity_centre_m, AtLeast(0), "m",
          "... or whose camera centres differ by more ...");
  v.Field("ambiguity_rms_px", o.ambiguity_rms_px, AtLeast(0), "px",
          "... while their corner RMS differ by less: unresolved");
  v.Field("corner_sigma_px", o.corner_sigma_px, Positive(), "px", "corner noise for the marker pose covariance");
}

struct AdmittedMarker {
  MarkerDetection detection;
  double side_m = 0.0;
  // `accepted`: every quality gate passed (the corners are trustworthy). A pose may be
  // used alone only when also `ambiguity == kResolved`.
  bool accepted = false;
  std::string reason = "ok";  // the first failed gate, or why the marker is unresolved
  MarkerAmbiguity ambiguity = MarkerAmbiguity::kUnresolved;
  std::vector<MarkerPoseHypothesis> hypotheses;  // positive-depth IPPE solutions, best first
  double rms_px = 0.0;
  double min_side_px = 0.0;
  double area_px2 = 0.0;
  double incidence_deg = 0.0;
  double contrast = 0.0;
  Matrix6d covariance = Matrix6d::Zero();  // of the best hypothesis, tangent [rho, phi]

  const MarkerPoseHypothesis* best() const { return hypotheses.empty() ? nullptr : &hypotheses[0]; }
};

AdmittedMarker AdmitMarker(const MarkerDetection& detection, double side_m, const Camera& camera,
                           const Image& gray, const AdmissionOptions& options);

// Covariance of a marker pose (tangent [rho, phi], left perturbation) from the corner
// Jacobian, for corner noise `sigma_px`.
Matrix6d MarkerPoseCovariance(const Camera& camera, const Rigid3d& camera_from_marker, double side_m,
                              double sigma_px);

// Resolves IPPE ambiguity from recent history: an unresolved marker takes the branch that
// agrees with a resolved measurement of the same marker at most `window_s` old, when exactly
// one branch does. Resolved markers are remembered.
class MarkerBranchHistory {
 public:
  explicit MarkerBranchHistory(double window_s = 0.15, double max_angle_deg = 10.0)
      : window_s_(window_s), max_angle_deg_(max_angle_deg) {}
  void Apply(TimestampNs timestamp_ns, const Camera& camera, double corner_sigma_px, AdmittedMarker* marker);

 private:
  struct Entry {
    TimestampNs timestamp_ns;
    Eigen::Quaterniond camera_from_marker;
  };
  double window_s_;
  double max_angle_deg_;
  std::map<int, Entry> last_resolved_;
};

// Reprojection RMS (px) of a marker pose against its detected corners; infinity when a
// corner is not projectable.
double MarkerReprojectionRms(const Camera& camera, const Rigid3d& camera_from_marker, double side_m,
                             const std::array<Eigen::Vector2d, 4>& corners_px);

}  // namespace monotag
