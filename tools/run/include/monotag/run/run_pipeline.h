#pragma once
// `monotag run`: a recording in, an output folder out (docs/outputs.md). Loads the
// configuration (defaults, --config, --set, flags), opens the recording, runs the mode
// (full, orb or markers) and writes every output through the output library.

#include "monotag/run/run_common.h"

namespace monotag {

// Throws ConfigError (exit 2), IoError (exit 3) or RunError (exit 1).
void RunRecording(const RunArgs& args);

}  // namespace monotag
