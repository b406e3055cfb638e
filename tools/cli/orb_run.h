#pragma once
// `monotag run --mode orb`: monocular ORB visual odometry, arbitrary scale, markers ignored.

#include "monotag/frontend/recording.h"
#include "run_common.h"
#include "run_config.h"

namespace monotag::cli {

void RunOrbMode(const RunArgs& args, const RunConfig& config, Recording recording);

}  // namespace monotag::cli
