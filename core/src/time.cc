#include "monotag/core/time.h"

#include <stdexcept>
#include <string>

namespace monotag {

bool ParseDecimalSecondsToNs(const std::string& text, TimestampNs* t_ns) {
  const size_t dot = text.find('.');
  try {
    size_t used = 0;
    const std::string integral = text.substr(0, dot);
    const long long seconds = std::stoll(integral, &used);
    if (used != integral.size()) return false;
    long long fraction_ns = 0;
    if (dot != std::string::npos) {
      std::string fraction = text.substr(dot + 1);
      if (fraction.empty()) fraction = "0";
      for (char c : fraction)
        if (c < '0' || c > '9') return false;
      fraction = (fraction + "000000000").substr(0, 9);
      fraction_ns = std::stoll(fraction);
    }
    // Beyond about 292 years int64 nanoseconds overflow (undefined behaviour): refused.
    if (seconds > kMaxTimestampSeconds || seconds < -kMaxTimestampSeconds) return false;
    const bool negative = !integral.empty() && integral[0] == '-';
    *t_ns = seconds * kNanosecondsPerSecond + (negative ? -fraction_ns : fraction_ns);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace monotag
