#pragma once
// Progress on long work: a redrawn bar on a terminal, a plain log line every 10 % otherwise.

#include <string>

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
};

}  // namespace monotag
