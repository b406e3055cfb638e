#pragma once
// The effective configuration of `monotag run`: defaults in code, a profile (--config)
// and --set overrides on top, then the command-line flags. Every section is an options
// struct that declares its fields once (option_list.h); reading, writing
// effective_config.json, validation and `monotag config --list` all come from those lists.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "monotag/core/option_list.h"
#include "monotag/frontend/marker_admission.h"
#include "monotag/tracker/marker_reconstruction.h"
#include "monotag/tracker/monocular_tracker.h"

namespace monotag {

struct RunConfig {
  std::string mode = "full";       // full | markers | orb
  std::string detector = "aruco";  // aruco | apriltag | path to a plugin .so
  nlohmann::json detector_config = nlohmann::json::object();  // the detector's own section
  AdmissionOptions admission;
  MarkerReconstructionOptions reconstruction;  // section marker_map (mode markers)
  MonocularTrackerOptions tracker;             // sections tracker and metric (modes full, orb)
  bool publish_arbitrary_scale = false;        // section output: also publish maps never metric
  int threads = 2;

  // Throws ConfigError for unknown keys and invalid values, naming the key and the value.
  static RunConfig FromJson(const nlohmann::json& json);
  nlohmann::json ToJson() const;  // detector section included with the detector's defaults
  // False with `error` naming the first field out of its range and its value.
  bool IsValid(std::string* error) const;
};

// Defaults <- profile file (if any) <- --set overrides <- command-line flags.
RunConfig LoadRunConfig(const std::string& profile_path, const std::vector<std::string>& sets, const std::string& mode,
                        const std::string& detector, int threads);

// Every key of `monotag run`'s configuration with its default, unit, range and meaning,
// the built-in detectors' sections included.
std::vector<OptionInfo> ListRunOptions();

}  // namespace monotag
