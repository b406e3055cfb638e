#pragma once

namespace CLI {
class App;
}

namespace monotag::cli {

// `monotag print markers|board|constellation`: printable PDF or SVG at exact size.
void AddPrintCommand(CLI::App* app);

}  // namespace monotag::cli
