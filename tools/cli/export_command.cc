#include "export_command.h"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "monotag/core/atlas_file.h"
#include "monotag/core/errors.h"
#include "monotag/core/logging.h"
#include "monotag/core/staged_directory.h"
#include "monotag/export/hdf5_export.h"
#include "monotag/export/map_export.h"
#include "monotag/export/trajectory_export.h"

namespace monotag::cli {
namespace {

struct ExportArgs {
  std::string run;
  std::string format;
  std::string out;
  std::string atlas;
  bool force = false;
};

void RunExport(const ExportArgs& args) {
  const bool map_format = args.format == "colmap" || args.format == "ply";
  if (map_format && args.atlas.empty())
    throw ConfigError("--format " + args.format + " exports keyframes and map points, which a run keeps in its Atlas: "
                      "run with --atlas-out FILE, then export with --atlas FILE");
  const RunRecords run = ReadRunRecords(args.run);
  std::optional<LoadedAtlas> atlas;
  if (map_format) {
    atlas.emplace(ReadAtlasFile(args.atlas));
    if (atlas->provenance.made_from != run.input)
      Log()->warn("export: the Atlas '{}' was made from '{}', the run '{}' read '{}'", args.atlas,
                  atlas->provenance.made_from, args.run, run.input);
  }
  StagedDirectory out(args.out, args.force, {args.run, args.atlas, run.input});
  int written = 0;
  if (args.format == "hdf5") {
    WriteHdf5Export(run, out.path() + "/demo.hdf5");
    written = static_cast<int>(run.frames.size());
  } else if (map_format) {
    for (size_t m = 0; m < atlas->atlas.maps().size(); ++m) {
      const Map& map = *atlas->atlas.maps()[m];
      if (map.empty()) continue;
      if (args.format == "colmap")
        WriteColmapModel(map, *atlas->provenance.camera, out.path() + "/" + MapName(static_cast<int>(m)));
      else
        WriteMapPly(map, out.path() + "/" + MapName(static_cast<int>(m)) + ".ply");
      ++written;
    }
  } else {
    written = WriteTrajectoryExport(run, args.format, out.path());
  }
  out.Commit();
  Log()->info("export: {} {} into {}", written,
              args.format == "hdf5" ? "frames" : map_format ? "map(s)" : "poses", args.out);
}

}  // namespace

void AddExportCommand(CLI::App* app) {
  auto args = std::make_shared<ExportArgs>();
  CLI::App* cmd = app->add_subcommand("export", "Export a finished run's trajectories or maps for other tools");
  cmd->add_option("run", args->run, "Output folder of `monotag run`")->required();
  cmd->add_option("--format", args->format, "tum, euroc, kitti, colmap, ply or hdf5")
      ->required()
      ->check(CLI::IsMember({"tum", "euroc", "kitti", "colmap", "ply", "hdf5"}));
  cmd->add_option("--out", args->out, "Folder to create")->required();
  cmd->add_option("--atlas", args->atlas, "The run's saved Atlas (--atlas-out): needed by colmap and ply");
  cmd->add_flag("--force", args->force, "Replace an existing export folder");
  cmd->callback([args] { RunExport(*args); });
}

}  // namespace monotag::cli
