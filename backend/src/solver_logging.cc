#include "monotag/backend/solver_logging.h"

#include <glog/logging.h>

namespace monotag {

void QuietSolverLogging() { FLAGS_minloglevel = google::GLOG_ERROR; }

}  // namespace monotag
