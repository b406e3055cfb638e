#pragma once
// Progress on long work: on a terminal a redrawn bar with the rate and the time left, a log
// line every 10 % otherwise (with the same figures); nothing at -v 0 (below info).

#include <string>

#include "monotag/core/stopwatch.h"

namespace monotag {

class Progress {
 public:
  explicit Progress(std::string label);
  void Update(int done, int total);
  void Finish();

 private:
  std::string label_;
  bool terminal_;
  int last_decile_ = -1;
  bool drawn_ = false;
  Stopwatch watch_;
};

}  // namespace monotag
