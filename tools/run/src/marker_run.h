#pragma once
// `monotag run --mode markers`: marker-only metric reconstruction of a recording.

#include "monotag/frontend/recording.h"
#include "monotag/run/run_common.h"
#include "monotag/run/run_config.h"

namespace monotag {

// Reads the marker configuration, adopts its dictionary, reuses cached observations, runs
// the reconstruction and writes the output folder atomically.
void RunMarkerMode(const RunArgs& args, RunConfig config, Recording recording);

}  // namespace monotag
