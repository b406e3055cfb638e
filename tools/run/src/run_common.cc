#include "monotag/run/run_common.h"

#include <stdexcept>

#include "monotag/core/errors.h"
#include "monotag/frontend/recording.h"

namespace monotag {

std::vector<std::string> RunInputs(const RunArgs& args, const Recording& recording) {
  return {args.input, args.calib, args.markers, args.config, recording.markers_path, args.atlas_in};
}

FrameRange FrameRangeOf(const std::string& text) {
  if (text.empty()) return {0, -1};
  const size_t colon = text.find(':');
  if (colon == std::string::npos) throw ConfigError("--frames '" + text + "': expected A:B");
  try {
    const int64_t first = colon == 0 ? 0 : std::stoll(text.substr(0, colon));
    const int64_t last = colon + 1 == text.size() ? -1 : std::stoll(text.substr(colon + 1));
    if (first < 0 || (last >= 0 && last <= first)) throw ConfigError("--frames '" + text + "': need 0 <= A < B");
    return {first, last};
  } catch (const std::logic_error&) {
    throw ConfigError("--frames '" + text + "': expected whole numbers A:B");
  }
}

}  // namespace monotag
