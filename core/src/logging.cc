#include "monotag/core/logging.h"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace monotag {

std::shared_ptr<spdlog::logger> Log() {
  static std::shared_ptr<spdlog::logger> logger = [] {
    auto created = spdlog::stderr_color_mt("monotag");
    created->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
    return created;
  }();
  return logger;
}

void SetLogVerbosity(int verbosity) {
  Log()->set_level(verbosity <= 0   ? spdlog::level::warn
                   : verbosity == 1 ? spdlog::level::info
                                    : spdlog::level::debug);
}

}  // namespace monotag
