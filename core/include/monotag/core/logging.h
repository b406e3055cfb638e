#pragma once
// One named spdlog logger for the whole library; tools choose its level and sink.

#include <memory>

namespace spdlog {
class logger;
}

namespace monotag {

std::shared_ptr<spdlog::logger> Log();
// 0 = warnings and errors, 1 = info (default), 2 = debug.
void SetLogVerbosity(int verbosity);

}  // namespace monotag
