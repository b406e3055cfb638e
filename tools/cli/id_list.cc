#include "id_list.h"

#include <cstdio>
#include <sstream>

#include "monotag/core/errors.h"
#include "monotag/frontend/marker_dictionary.h"

namespace monotag::cli {

std::vector<int> ParseIdList(const std::string& text, const std::string& dictionary, const std::string& option) {
  const int size = MarkerDictionarySize(dictionary);
  std::vector<int> ids;
  std::stringstream items(text);
  std::string item;
  while (std::getline(items, item, ',')) {
    int first = 0, last = 0;
    char dash = 0, extra = 0;
    const int read = std::sscanf(item.c_str(), "%d%c%d%c", &first, &dash, &last, &extra);
    if (read == 1) {
      last = first;
    } else if (read != 3 || dash != '-' || last < first) {
      throw ConfigError(option + " '" + text + "' must look like 0-3,7");
    }
    if (first < 0 || last >= size)
      throw ConfigError(option + ": id " + std::to_string(first < 0 ? first : last) + " is not in " + dictionary +
                        " (0.." + std::to_string(size - 1) + ")");
    for (int id = first; id <= last; ++id) ids.push_back(id);
  }
  if (ids.empty()) throw ConfigError(option + " names no marker");
  return ids;
}

}  // namespace monotag::cli
