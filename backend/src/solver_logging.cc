#include "monotag/backend/solver_logging.h"

#include <glog/logging.h>

namespace monotag {

// Errors too: every solve reports whether its result is usable, and the caller acts on that.
void QuietSolverLogging() { FLAGS_minloglevel = google::GLOG_FATAL; }

}  // namespace monotag
