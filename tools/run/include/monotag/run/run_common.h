#pragma once
// What `monotag run` is asked to do: its arguments, as the command line gives them.

#include <cstdint>
#include <string>
#include <vector>

namespace monotag {

struct Recording;

struct RunArgs {
  std::string input;
  std::string out;
  std::string mode;
  std::string detector;
  std::string config;
  std::vector<std::string> sets;
  std::string calib;
  std::string markers;
  int threads = 0;
  std::string frames;  // "A:B": only input frames A <= index < B
  bool calib_scale = false;  // scale a calibration made at another resolution
  std::string atlas_in;      // a saved Atlas to start from (modes full and orb)
  std::string atlas_out;     // where the final Atlas is saved
  bool force = false;
};

struct FrameRange {
  int64_t first = 0;
  int64_t end = -1;  // -1: to the end of the recording
};

// Every file or folder a run reads: an output may never be, contain or lie inside one.
std::vector<std::string> RunInputs(const RunArgs& args, const Recording& recording);

// "A:B", "A:" or ":B" (empty: every frame). Throws ConfigError.
FrameRange FrameRangeOf(const std::string& text);

}  // namespace monotag
