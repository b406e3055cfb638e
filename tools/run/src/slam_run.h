#pragma once
// `monotag run` in the SLAM modes. Mode full (the default): marker-aided metric SLAM — the
// marker front end feeds every frame's static-marker evidence and marker masks to the ORB
// tracker, whose maps become metric through known-size anchors (docs/method.md). Mode orb:
// the same tracker with markers ignored, arbitrary scale.

#include "monotag/frontend/recording.h"
#include "monotag/run/run_common.h"
#include "monotag/run/run_config.h"

namespace monotag {

void RunSlamMode(const RunArgs& args, RunConfig config, Recording recording);

}  // namespace monotag
