#pragma once
// File helpers that keep outputs safe: atomic writes (temp file + rename) and output
// folders that are never overwritten without an explicit --force.

#include <functional>
#include <string>

namespace monotag {

std::string ReadTextFile(const std::string& path);  // throws IoError naming the file

// Calls `visit(line, line_number)` for every line of a text file that is neither empty nor
// a '#' comment; numbers count from 1 and a trailing '\r' is dropped.
void ForEachDataLine(const std::string& path, const std::function<void(const std::string&, int)>& visit);

// Writes to `path.tmp-<pid>` then renames over `path`, so readers never see half a file.
void WriteFileAtomically(const std::string& path, const std::string& content);

// Whether `inner` is `outer` or lies inside it, both resolved (absolute, symbolic links
// followed as far as they exist): what keeps an output off the files a command reads.
bool PathIsWithin(const std::string& inner, const std::string& outer);

// Creates `path` (and parents). If it exists and is not empty: throws IoError unless
// `force`, in which case its contents are removed first.
void PrepareOutputDirectory(const std::string& path, bool force);

}  // namespace monotag
