#pragma once
// Writes a rendered scene as a recording folder (docs/recording_format.md) with its ground truth.
// The folder is built as `OUT.partial` and moved into place when complete, so an
// interrupted run never leaves a half recording under the final name.

#include <functional>
#include <string>

#include "monotag/synth/scene.h"

namespace monotag::synth {

struct WriteOptions {
  bool force = false;
  int num_threads = 2;
  std::function<void(int done, int total)> progress;  // may be empty
};

struct WriteStats {
  int frames = 0;
  double render_seconds = 0.0;  // rendering only
  double total_seconds = 0.0;   // rendering + encoding + writing
};

WriteStats WriteSyntheticRecording(const Scene& scene, const std::string& out_path,
                                   const WriteOptions& options);

}  // namespace monotag::synth
