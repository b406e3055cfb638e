#include "monotag/run/progress.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cstdio>

#include "monotag/core/logging.h"

namespace monotag {
namespace {

// "12.3/s, 40 s left" from the items done so far and the time they took.
std::string RateAndRemaining(int done, int total, double elapsed_s) {
  char text[64];
  if (done <= 0 || elapsed_s <= 0.0) return "";
  const double rate = done / elapsed_s;
  const double left = (total - done) / rate;
  if (left >= 90.0)
    std::snprintf(text, sizeof(text), "%.1f/s, %d min %02d s left", rate, static_cast<int>(left) / 60,
                  static_cast<int>(left) % 60);
  else
    std::snprintf(text, sizeof(text), "%.1f/s, %.0f s left", rate, left);
  return text;
}

}  // namespace

Progress::Progress(std::string label) : label_(std::move(label)), terminal_(::isatty(STDERR_FILENO) != 0) {}

void Progress::Update(int done, int total) {
  if (total <= 0 || !Log()->should_log(spdlog::level::info)) return;
  const std::string rate = RateAndRemaining(done, total, watch_.Seconds());
  if (terminal_) {
    constexpr int kWidth = 30;
    const int filled = done * kWidth / total;
    std::fprintf(stderr, "\r%s [%.*s%*s] %d/%d  %s   ", label_.c_str(), filled, "##############################",
                 kWidth - filled, "", done, total, rate.c_str());
    std::fflush(stderr);
    drawn_ = true;
    return;
  }
  const int decile = done * 10 / total;
  if (decile != last_decile_) {
    last_decile_ = decile;
    Log()->info("{}: {}/{} ({}%){}", label_, done, total, done * 100 / total, rate.empty() ? "" : ", " + rate);
  }
}

void Progress::Finish() {
  if (terminal_ && drawn_) std::fprintf(stderr, "\n");
  drawn_ = false;
}

}  // namespace monotag
