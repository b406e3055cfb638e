#include "print_command.h"

#include "id_list.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "monotag/calib/print_sheet.h"
#include "monotag/core/errors.h"
#include "monotag/core/output_guard.h"
#include "monotag/frontend/marker_config.h"

namespace monotag::cli {
namespace {

struct PrintArgs {
  std::string dictionary = "DICT_4X4_50";
  std::string ids;
  double side_mm = 0.0;
  std::string squares = "5x7";
  std::string board = "charuco";
  double square_mm = 40.0;
  double marker_mm = 20.0;
  std::string layout;
  calib::SheetOptions sheet;
  std::string out;
  bool force = false;
};

void PrintMarkersCommand(const PrintArgs& args) {
  RefuseToOverwrite(args.out, args.force);
  if (!(args.side_mm > 0.0)) throw ConfigError("print: --side-mm must be positive");
  std::vector<calib::PrintedMarker> markers;
  for (int id : ParseIdList(args.ids, args.dictionary, "print: --ids")) markers.push_back({id, args.side_mm, ""});
  calib::PrintMarkers(args.out, args.dictionary, markers, args.sheet);
}

void PrintBoardCommand(const PrintArgs& args) {
  RefuseToOverwrite(args.out, args.force);
  calib::BoardSpec board;
  board.type = args.board;
  calib::ParseSquares(args.squares, &board);
  board.square_m = args.square_mm / 1000.0;
  board.marker_m = args.marker_mm / 1000.0;
  board.dictionary = args.dictionary;
  calib::PrintBoard(args.out, board, args.sheet);
}

// Every face of a constellation's layout file, labelled with the constellation's name.
void PrintConstellationCommand(const PrintArgs& args) {
  RefuseToOverwrite(args.out, args.force);
  const nlohmann::json markers_json = {{"dictionary", args.dictionary},
                                       {"constellations", {{{"name", "fixture"}, {"layout", args.layout}}}}};
  const MarkerConfig config = ParseMarkerConfig(markers_json, ".", "print --layout");
  std::vector<calib::PrintedMarker> faces;
  for (const LayoutMarker& m : config.constellations[0].markers)
    faces.push_back({m.id, 1000.0 * m.side_m, config.constellations[0].name});
  calib::PrintMarkers(args.out, args.dictionary, faces, args.sheet);
}

void AddSheetOptions(CLI::App* cmd, PrintArgs* args) {
  cmd->add_option("--out", args->out, "PDF or SVG file to write")->required();
  cmd->add_option("--page", args->sheet.page, "Page size")->check(CLI::IsMember({"a4", "letter"}));
  cmd->add_flag("--force", args->force, "Replace an existing file");
}

}  // namespace

void AddPrintCommand(CLI::App* app) {
  CLI::App* print = app->add_subcommand("print", "Printable markers, calibration boards and constellation faces");
  print->require_subcommand(1);
  auto args = std::make_shared<PrintArgs>();

  CLI::App* markers = print->add_subcommand("markers", "Markers of a dictionary at an exact side");
  markers->add_option("--dictionary", args->dictionary, "Marker dictionary");
  markers->add_option("--ids", args->ids, "Ids, e.g. 0-3,7")->required();
  markers->add_option("--side-mm", args->side_mm, "Side of the black square (mm)")->required();
  AddSheetOptions(markers, args.get());
  markers->callback([args] { PrintMarkersCommand(*args); });

  CLI::App* board = print->add_subcommand("board", "A ChArUco board or chessboard for monotag calib camera");
  board->add_option("--board", args->board, "Board type")->check(CLI::IsMember({"charuco", "chessboard"}));
  board->add_option("--squares", args->squares, "Squares across x and y, e.g. 5x7");
  board->add_option("--square-mm", args->square_mm, "Square side (mm)");
  board->add_option("--marker-mm", args->marker_mm, "ChArUco marker side (mm)");
  board->add_option("--dictionary", args->dictionary, "ChArUco marker dictionary (default DICT_4X4_50)");
  AddSheetOptions(board, args.get());
  board->callback([args] { PrintBoardCommand(*args); });

  CLI::App* constellation = print->add_subcommand("constellation", "The faces of a constellation layout file");
  constellation->add_option("--layout", args->layout, "Layout file (schema monotag.constellation/1)")->required();
  constellation->add_option("--dictionary", args->dictionary, "Its markers' dictionary");
  AddSheetOptions(constellation, args.get());
  constellation->callback([args] { PrintConstellationCommand(*args); });
}

}  // namespace monotag::cli
