#pragma once
// What the `monotag run` modes share: their arguments, timing, JSON output and frame ranges.

#include <chrono>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace monotag::cli {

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
  bool force = false;
};

using Clock = std::chrono::steady_clock;
inline double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

inline std::string Dump(const nlohmann::json& json) { return json.dump(2) + "\n"; }

// "A:B", "A:" or ":B" -> [first, last); last = -1 for "to the end". Throws ConfigError.
std::pair<int64_t, int64_t> ParseFrameRange(const std::string& text);

}  // namespace monotag::cli
