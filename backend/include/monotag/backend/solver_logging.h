#pragma once
// Ceres writes its solver warnings (for example a rank-deficient step it then retries with
// more damping) through glog to stderr. MonoTag reports solver outcomes in its own results
// and logs; command-line tools call this once to keep only glog's errors.

namespace monotag {

void QuietSolverLogging();

}  // namespace monotag
