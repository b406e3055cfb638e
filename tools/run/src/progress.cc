#include "monotag/run/progress.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cstdio>

#include "monotag/core/logging.h"

namespace monotag {

Progress::Progress(std::string label) : label_(std::move(label)), terminal_(::isatty(STDERR_FILENO) != 0) {}

void Progress::Update(int done, int total) {
  if (total <= 0) return;
  if (terminal_) {
    constexpr int kWidth = 30;
    const int filled = done * kWidth / total;
    std::fprintf(stderr, "\r%s [%.*s%*s] %d/%d", label_.c_str(), filled,
                 "##############################", kWidth - filled, "", done, total);
    std::fflush(stderr);
    drawn_ = true;
    return;
  }
  const int decile = done * 10 / total;
  if (decile != last_decile_) {
    last_decile_ = decile;
    Log()->info("{}: {}/{} ({}%)", label_, done, total, done * 100 / total);
  }
}

void Progress::Finish() {
  if (terminal_ && drawn_) std::fprintf(stderr, "\n");
  drawn_ = false;
}

}  // namespace monotag
