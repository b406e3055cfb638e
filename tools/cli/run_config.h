#pragma once
// The effective configuration of `monotag run`: defaults in code, a profile (--config)
// and --set overrides on top, validated in one place, written as effective_config.json.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "monotag/frontend/marker_admission.h"
#include "monotag/tracker/marker_reconstruction.h"
#include "monotag/tracker/marker_tracking.h"
#include "monotag/tracker/monocular_tracker.h"

namespace monotag::cli {

struct RunConfig {
  std::string mode = "full";      // full | markers | orb
  std::string detector = "aruco";  // aruco | apriltag | path to a plugin .so
  nlohmann::json detector_config = nlohmann::json::object();  // the detector's own section
  AdmissionOptions admission;
  MarkerReconstructionOptions reconstruction;
  MonocularTrackerOptions tracker;       // modes full and orb (its `metric` part: see below)
  MetricOptions metric;                  // mode full
  bool publish_arbitrary_scale = false;  // mode full: also publish maps that never became metric
  int threads = 2;

  // Throws ConfigError for unknown keys and invalid values, naming the key.
  static RunConfig FromJson(const nlohmann::json& json);
  nlohmann::json ToJson() const;  // detector section included with the detector's defaults
};

// Defaults <- profile file (if any) <- --set overrides <- command-line flags.
RunConfig LoadRunConfig(const std::string& profile_path, const std::vector<std::string>& sets, const std::string& mode,
                        const std::string& detector, int threads);

}  // namespace monotag::cli
