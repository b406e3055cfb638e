#pragma once
// Timestamps are int64 nanoseconds inside MonoTag and seconds (double) only in exports.

#include <cmath>
#include <cstdint>
#include <string>

namespace monotag {

using TimestampNs = int64_t;

constexpr TimestampNs kNanosecondsPerSecond = 1'000'000'000;

inline double NsToSeconds(TimestampNs t_ns) { return static_cast<double>(t_ns) * 1e-9; }

// Rounds to the nearest nanosecond so that "0.1" parsed from text maps to 100000000.
inline TimestampNs SecondsToNs(double t_s) {
  return static_cast<TimestampNs>(std::llround(t_s * 1e9));
}

// The largest whole number of seconds whose nanoseconds fit in TimestampNs (~292 years).
constexpr long long kMaxTimestampSeconds = 9'223'372'035LL;

// Parses decimal seconds ("1403715274.312143104") to ns without going through double, so
// 19-digit timestamps keep every nanosecond. False on malformed text and on values beyond
// ±kMaxTimestampSeconds.
bool ParseDecimalSecondsToNs(const std::string& text, TimestampNs* t_ns);

}  // namespace monotag
