#pragma once
// Output files are never replaced without --force (the commands that write one file).

#include <filesystem>
#include <string>

#include "monotag/core/errors.h"

namespace monotag {

inline void RefuseToOverwrite(const std::string& path, bool force) {
  if (!path.empty() && !force && std::filesystem::exists(path))
    throw IoError("output '" + path + "' exists (use --force to replace it)");
}

}  // namespace monotag
