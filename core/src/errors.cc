#include "monotag/core/errors.h"

namespace monotag {

void ThrowInvariant(const char* file, int line, const std::string& message) {
  throw RunError(std::string("internal error at ") + file + ":" + std::to_string(line) + ": " +
                 message);
}

}  // namespace monotag
