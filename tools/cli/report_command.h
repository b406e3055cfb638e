#pragma once

namespace CLI {
class App;
}

namespace monotag::cli {

// `monotag report OUT --out FOLDER [--ref REF]`: plots (PNG and SVG) and one self-contained
// HTML page of a run, drawn by tools/report/monotag_report.py with Debian's matplotlib.
void AddReportCommand(CLI::App* app);

}  // namespace monotag::cli
