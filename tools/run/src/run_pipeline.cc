#include "monotag/run/run_pipeline.h"

#include "marker_run.h"
#include "monotag/core/errors.h"
#include "monotag/frontend/recording.h"
#include "monotag/run/run_config.h"
#include "slam_run.h"

namespace monotag {

void RunRecording(const RunArgs& args) {
  FrameRangeOf(args.frames);  // a bad range is refused before anything is written
  RunConfig config = LoadRunConfig(args.config, args.sets, args.mode, args.detector, args.threads);
  Recording recording = OpenRecording(args.input, {}, args.calib);
  if (!recording.camera)
    throw ConfigError("no camera calibration for '" + args.input + "': give --calib FILE (or a recording.json camera)");
  if (config.mode == "markers") {
    if (!args.atlas_in.empty() || !args.atlas_out.empty())
      throw ConfigError("--atlas-in and --atlas-out need mode full or orb: mode markers makes no ORB map");
    RunMarkerMode(args, std::move(config), std::move(recording));
  } else {
    RunSlamMode(args, std::move(config), std::move(recording));
  }
}

}  // namespace monotag
