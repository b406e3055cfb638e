#pragma once
// Ceres writes its solver warnings (for example a rank-deficient step it then retries with
// more damping) through glog to stderr. MonoTag reports solver outcomes in its own results
// and logs; command-line tools call this once to keep glog quiet but for fatal errors.

namespace monotag {

void QuietSolverLogging();

}  // namespace monotag
