// The mocapdb executable: CLI11 parsing of every command into the plain option structs of
// cli/commands.h. This is the one place that catches exceptions (house rule 9): CLI11's parse
// errors become exit status 2, anything else escaping a command is a bug (exit 70).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>

#include "cli/commands.h"
#include "cli/exit_codes.h"

namespace {

using mocapdb::cli::OutputOptions;

void AddOutputFlags(CLI::App* cmd, OutputOptions* out) {
  cmd->add_flag("--json", out->json, "Print JSON instead of a table");
  cmd->add_option("-o,--out", out->out, "Write the output to FILE instead of standard output");
  cmd->add_flag("-q,--quiet", out->quiet, "No progress bar or warnings on standard error");
}

int Main(int argc, char** argv) {
  CLI::App app{"mocapdb: a motion capture archive with similarity search"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "mocapdb 0.1.0");

  mocapdb::cli::ImportOptions import_opts;
  CLI::App* import = app.add_subcommand("import", "Import BVH files or folders into an archive");
  import->add_option("DB", import_opts.archive, "Archive file (created if missing)")->required();
  import->add_option("PATH", import_opts.paths, "Files or folders (recursive)")->required();
  import->add_option("--labels", import_opts.labels_pattern,
                     "Labels from file names, e.g. '{dataset}_{content}_{style}_{take}'");
  import->add_option("--tag", import_opts.tags, "Label every file with key=value (repeatable)");
  bool no_sidecar = false;
  import->add_flag("--no-sidecar", no_sidecar, "Ignore NAME.json label files beside the motions");
  import->add_option("-j,--jobs", import_opts.jobs, "Parsing threads (default: all cores)")
      ->check(CLI::Range(0, 256));
  AddOutputFlags(import, &import_opts.output);

  mocapdb::cli::ListOptions list_opts;
  CLI::App* list = app.add_subcommand("list", "List motions, optionally filtered");
  list->add_option("DB", list_opts.archive, "Archive file")->required();
  list->add_option("--where", list_opts.where,
                   "SQL filter over fields (id, name, format, frames, fps, duration, joints, "
                   "source) and labels, e.g. \"content = 'walk' AND frames > 100\"");
  AddOutputFlags(list, &list_opts.output);

  mocapdb::cli::InfoOptions info_opts;
  CLI::App* info = app.add_subcommand("info", "Show one motion: fields, labels, skeleton");
  info->add_option("DB", info_opts.archive, "Archive file")->required();
  info->add_option("MOTION", info_opts.motion, "Motion id or name")->required();
  AddOutputFlags(info, &info_opts.output);

  mocapdb::cli::RemoveOptions rm_opts;
  CLI::App* rm = app.add_subcommand("rm", "Remove motions (all or none)");
  rm->add_option("DB", rm_opts.archive, "Archive file")->required();
  rm->add_option("MOTION", rm_opts.motions, "Motion ids or names")->required();
  AddOutputFlags(rm, &rm_opts.output);

  mocapdb::cli::ExportOptions export_opts;
  CLI::App* exp = app.add_subcommand("export", "Export a stored motion as BVH, CSV or JSON");
  exp->add_option("DB", export_opts.archive, "Archive file")->required();
  exp->add_option("MOTION", export_opts.motion, "Motion id or name")->required();
  exp->add_option("--format", export_opts.format, "bvh (default), csv (world positions) or json")
      ->check(CLI::IsMember({"bvh", "csv", "json"}));
  exp->add_option("--frames", export_opts.frames, "Frames A:B, 0-based, inclusive");
  exp->add_option("-o,--out", export_opts.out, "Output file (default: standard output)");

  mocapdb::cli::DemoDataOptions demo_opts;
  CLI::App* demo = app.add_subcommand("demo-data", "Write the procedural demo motions as BVH");
  demo->add_option("DIR", demo_opts.folder, "Folder for the BVH files (created)")->required();
  demo->add_option("--seed", demo_opts.seed, "Random seed");
  demo->add_option("--takes", demo_opts.takes, "Takes per content and style")
      ->check(CLI::Range(1, 100));
  AddOutputFlags(demo, &demo_opts.output);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : mocapdb::cli::kExitUsage;
  }
  import_opts.sidecars = !no_sidecar;

  if (import->parsed()) return mocapdb::cli::RunImport(import_opts);
  if (list->parsed()) return mocapdb::cli::RunList(list_opts);
  if (info->parsed()) return mocapdb::cli::RunInfo(info_opts);
  if (rm->parsed()) return mocapdb::cli::RunRemove(rm_opts);
  if (exp->parsed()) return mocapdb::cli::RunExport(export_opts);
  if (demo->parsed()) return mocapdb::cli::RunDemoData(demo_opts);
  return mocapdb::cli::kExitUsage;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mocapdb: internal error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "mocapdb: internal error\n");
  }
  return mocapdb::cli::kExitInternal;
}
