#pragma once
// Marker ids typed on the command line: "0-3,7" -> {0, 1, 2, 3, 7}.

#include <string>
#include <vector>

namespace monotag::cli {

// Checked against `dictionary`; `option` names the flag in errors (ConfigError).
std::vector<int> ParseIdList(const std::string& text, const std::string& dictionary, const std::string& option);

}  // namespace monotag::cli
