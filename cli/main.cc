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

void AddPrepareFlags(CLI::App* cmd, mocapdb::cli::PrepareFlags* f) {
  const char* group = "Preparation";
  cmd->add_option("--preset", f->preset,
                  "default (measured best), paper (the source paper's) or positions (plain)")
      ->group(group);
  cmd->add_option("--joints", f->joints,
                  "all, full, upper, lower, arms, legs, or a comma-separated list of joints")
      ->group(group);
  cmd->add_flag("--world", f->world, "Raw world coordinates instead of root-relative")
      ->group(group);
  cmd->add_flag("--face-forward", f->face_forward, "Turn every frame to face one way")
      ->group(group);
  cmd->add_flag("--body-scale", f->body_scale, "Divide by body height")->group(group);
  cmd->add_option("--resample", f->resample_hz, "Resample to this frame rate (Hz); 0 = keep")
      ->group(group);
  cmd->add_option("--keep-fraction", f->keep_fraction,
                  "Keep about this fraction of frames as A-LTK keypoints, in [0, 1] (0: use "
                  "the --delta/--epsilon thresholds)")
      ->group(group);
  cmd->add_option("--delta", f->delta, "Absolute rule-1 keypoint threshold (paper: 1.0)")
      ->group(group);
  cmd->add_option("--epsilon", f->epsilon, "Absolute rule-2 keypoint threshold (paper: 0.1)")
      ->group(group);
  cmd->add_flag("--literal-rule2", f->literal_rule2, "Use the paper's printed rule-2 formula")
      ->group(group);
  cmd->add_option("--keypoint-spacing", f->keypoint_spacing,
                  "How --keep-fraction picks frames: slots (default: the peak of each equal "
                  "slot), even, or deviation (rule 1 over the clip)")
      ->group(group)
      ->check(CLI::IsMember({"slots", "even", "deviation"}));
  cmd->add_option("--feature", f->feature,
                  "Local feature: 7 (positions), 8 (differences), 9 (both)")
      ->group(group);
  cmd->add_option("--width", f->width, "Local feature half-width t in frames (paper: 0)")
      ->group(group);
  cmd->add_option("--arm-weight", f->arm_weight, "Weight of the arm joints' coordinates (1 = even)")
      ->group(group);
  cmd->add_option("--center", f->center,
                  "Subtract each clip's own posture: 0 no, 1 its mean pose, 2 its first frame")
      ->group(group)
      ->check(CLI::Range(0, 2));
  cmd->add_option("--velocity-weight", f->velocity_weight,
                  "Append joint velocities with this weight (0 = none)")
      ->group(group);
  cmd->add_option("--trajectory-weight", f->trajectory_weight,
                  "Append the pelvis velocity in the body's heading frame with this weight")
      ->group(group);
  cmd->add_option("--clip-heading", f->clip_heading,
                  "1: turn each clip about the vertical to face forward by its mean heading; 0 no")
      ->group(group)
      ->check(CLI::Range(0, 1));
  cmd->add_option("--speed-weight", f->speed_weight,
                  "Append the head, wrist and ankle speeds with this weight (0 = none)")
      ->group(group);
  cmd->add_option("--hands-weight", f->hands_weight,
                  "Append the wrists (from the chest) and head in the body's frame, this weight")
      ->group(group);
  cmd->add_option("--relation-weight", f->relation_weight,
                  "Append hand-hand and hand-head distances and hand heights, this weight")
      ->group(group);
  cmd->add_option("--rotation-weight", f->rotation_weight,
                  "Append joint rotations from the rotation channels with this weight (0 = none)")
      ->group(group);
  cmd->add_option("--rotation-joints", f->rotation_joints,
                  "Whose rotations: a joint group (all, arms, ...) or Name,Name,...")
      ->group(group);
  cmd->add_option("--rotation-frame", f->rotation_frame,
                  "Rotations relative to the parent (local), in the body's heading frame "
                  "(heading) or relative to the trunk joint of the limb (trunk)")
      ->group(group)
      ->check(CLI::IsMember({"local", "heading", "trunk"}));
  cmd->add_flag("--canonical", f->canonical,
                "Compare on the 19 canonical joints, so that rigs that map to them compare")
      ->group(group);
  cmd->add_option("--gaps", f->gaps,
                  "Marker gaps: interpolate (linear in time, default) or reject (an error)")
      ->group(group)
      ->check(CLI::IsMember({"interpolate", "reject"}));
  cmd->add_option("--joint-map", f->joint_map,
                  "A JSON rig table mapping canonical joints to this rig's (implies --canonical)")
      ->group(group)
      ->check(CLI::ExistingFile);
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
  std::string asf;
  CLI::Option* fps =
      import
          ->add_option(
              "--fps", import_opts.parse.amc_fps,
              "Frame rate of AMC files, which do not store one (default: CMU's 120), and "
              "the sampling rate of FBX, glTF and Collada (default: FBX's time mode, else 30)")
          ->check(CLI::Range(0.001, 100000.0));
  import->add_option("--animation", import_opts.parse.animation,
                     "The animation to import from FBX, glTF or Collada files holding several "
                     "(name or 0-based index)");
  import->add_option("--asf", asf,
                     "The ASF skeleton of the AMC files (default: NAME.asf, SUBJECT.asf or the "
                     "only .asf beside each file)");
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
  CLI::App* exp =
      app.add_subcommand("export", "Export a stored motion as BVH, CSV, JSON, FBX or glTF");
  exp->add_option("DB", export_opts.archive, "Archive file")->required();
  exp->add_option("MOTION", export_opts.motion, "Motion id or name")->required();
  exp->add_option("--format", export_opts.format,
                  "bvh (default), csv (world positions), json, fbx (binary FBX 7.5), fbx-ascii, "
                  "gltf or glb (an animated skeleton; need -o)")
      ->check(CLI::IsMember({"bvh", "csv", "json", "fbx", "fbx-ascii", "gltf", "glb"}));
  exp->add_option("--frames", export_opts.frames, "Frames A:B, 0-based, inclusive");
  exp->add_option("-o,--out", export_opts.out, "Output file (default: standard output)");

  mocapdb::cli::DemoDataOptions demo_opts;
  CLI::App* demo = app.add_subcommand("demo-data", "Write the procedural demo motions as BVH");
  demo->add_option("DIR", demo_opts.folder, "Folder for the BVH files (created)")->required();
  demo->add_option("--seed", demo_opts.seed, "Random seed");
  demo->add_option("--takes", demo_opts.takes, "Takes per content and style")
      ->check(CLI::Range(1, 100));
  AddOutputFlags(demo, &demo_opts.output);

  mocapdb::cli::CompareOptions compare_opts;
  CLI::App* compare = app.add_subcommand("compare", "Score two clips with A-LTK, DTW and AMSS");
  compare->add_option("A", compare_opts.a, "BVH file, or a stored motion with --db")->required();
  compare->add_option("B", compare_opts.b, "BVH file, or a stored motion with --db")->required();
  compare->add_option("--db", compare_opts.archive,
                      "Archive holding stored motions named by id or name");
  compare->add_option("--measure", compare_opts.measure, "altk, dtw, amss or all")
      ->check(CLI::IsMember({"altk", "dtw", "amss", "all"}));
  compare->add_flag("--partial", compare_opts.partial,
                    "Find the best segment of the longer clip (subsequence alignment)");
  compare
      ->add_option("--slide", compare_opts.slide,
                   "With --partial: the paper's sliding window with this slide (frames)")
      ->check(CLI::PositiveNumber);
  compare->add_flag("--path", compare_opts.path, "Include the alignment path");
  compare->add_option("--frames", compare_opts.frames_a, "Frames A:B of clip A");
  compare->add_option("--frames-b", compare_opts.frames_b, "Frames A:B of clip B");
  AddPrepareFlags(compare, &compare_opts.prepare);
  AddOutputFlags(compare, &compare_opts.output);

  mocapdb::cli::SuggestOptions suggest_opts;
  CLI::App* suggest = app.add_subcommand(
      "suggest", "Suggest a label for unlabelled motions from their nearest labelled ones");
  suggest->add_option("DB", suggest_opts.archive, "Archive file")->required();
  suggest->add_option("--label", suggest_opts.label, "Label key to suggest")->required();
  suggest->add_option("--where", suggest_opts.where,
                      "Suggest for the motions passing this SQL filter (default: those lacking "
                      "the label)");
  suggest->add_option("-k", suggest_opts.k, "Neighbours that vote (default 10)");
  suggest->add_option("--measure", suggest_opts.measure, "altk, dtw or amss")
      ->check(CLI::IsMember({"altk", "dtw", "amss"}));
  suggest->add_flag("--apply", suggest_opts.apply,
                    "Store the suggestions of enough confidence as suggested labels");
  suggest->add_option("--min-confidence", suggest_opts.min_confidence,
                      "With --apply: the least confidence stored (default: the calibrated one)");
  suggest->add_flag("--calibrate", suggest_opts.calibrate,
                    "Leave-one-out over the labelled motions: precision and coverage per "
                    "threshold");
  suggest->add_option("--folds", suggest_opts.folds,
                      "With --calibrate: choose the threshold on the other folds of this key");
  suggest->add_option("--target-precision", suggest_opts.target_precision,
                      "With --folds: the precision the chosen threshold must reach (0.95)");
  suggest
      ->add_option("--rule", suggest_opts.rule,
                   "With --folds: lower (the precision's 95 % lower bound reaches the target, "
                   "the default) or point (the observed precision does)")
      ->check(CLI::IsMember({"lower", "point"}));
  suggest->add_option("--plot", suggest_opts.plot,
                      "With --calibrate: draw precision and coverage per threshold (.png/.svg)");
  suggest->add_option("-j,--jobs", suggest_opts.jobs, "Threads (default: all cores)");
  AddOutputFlags(suggest, &suggest_opts.output);

  mocapdb::cli::EvalOptions eval_opts;
  CLI::App* eval = app.add_subcommand("eval", "Run the paper's experiments on a labelled archive");
  eval->add_option("DB", eval_opts.archive, "Archive file")->required();
  eval->add_option("--label", eval_opts.label, "Label key whose values are the classes")
      ->required();
  eval->add_option("--measure", eval_opts.measures, "Comma-separated: altk,dtw,amss");
  eval->add_option("--experiment", eval_opts.experiment,
                   "loo (leave-one-out 1-NN) or composite (partial matching in composites)")
      ->check(CLI::IsMember({"loo", "composite"}));
  eval->add_option("--composites", eval_opts.composites, "Number of composites (default 30)")
      ->check(CLI::Range(1, 100000));
  eval->add_option("--seed", eval_opts.seed, "Seed for drawing the composites");
  eval->add_option("--seeds", eval_opts.seeds,
                   "Composites only: repeat with seeds S .. S + N - 1 and report the spread")
      ->check(CLI::Range(1, 10000));
  eval->add_option("--slide", eval_opts.slide,
                   "Sliding window slide in frames (paper: 20); 0 = subsequence alignment")
      ->check(CLI::Range(0, 100000));
  eval->add_option("-j,--jobs", eval_opts.threads, "Threads (default: all cores)")
      ->check(CLI::Range(0, 256));
  eval->add_flag("--mistakes", eval_opts.mistakes,
                 "List every wrong answer under the table (the JSON always has them)");
  eval->add_option("--resamples", eval_opts.resamples,
                   "Bootstrap resamples of the ranked-list intervals (default 1000)");
  eval->add_option("--bootstrap-seed", eval_opts.bootstrap_seed,
                   "Seed of the bootstrap resamples (default 1)");
  eval->add_option("--sweep", eval_opts.sweep,
                   "A JSON array of configurations, e.g. [{\"name\": \"arm5\", \"arm_weight\": "
                   "5}], each run on top of the preparation flags");
  eval->add_option("--folds", eval_opts.folds,
                   "Label key whose values are folds: choose the configuration with the best "
                   "mAP on the other folds, report it on each held-out fold (Experiment 1)");
  eval->add_option("--fold-count", eval_opts.fold_count,
                   "Deal the sorted values of --folds into N folds (default: one per value)");
  AddPrepareFlags(eval, &eval_opts.prepare);
  AddOutputFlags(eval, &eval_opts.output);

  mocapdb::cli::QueryOptions query_opts;
  CLI::App* query = app.add_subcommand("query", "Find the stored motions most similar to a clip");
  query->add_option("DB", query_opts.archive, "Archive file")->required();
  query->add_option("CLIP", query_opts.clip, "Query motion file (or use --id)");
  query->add_option("--id", query_opts.id, "A stored motion as the query (left out of results)")
      ->check(CLI::PositiveNumber);
  query->add_option("--frames", query_opts.frames, "Frames A:B of the query, 0-based, inclusive");
  query->add_option("--measure", query_opts.measure, "altk (default), dtw or amss")
      ->check(CLI::IsMember({"altk", "dtw", "amss"}));
  query->add_option("-k", query_opts.k, "Number of results (default 10)");
  query->add_option("--where", query_opts.where,
                    "SQL filter over fields and labels, as for list, e.g. \"style = 'sad'\"");
  query->add_flag("--partial", query_opts.partial,
                  "Best segment of each motion (subsequence alignment)");
  query
      ->add_option("--slide", query_opts.slide,
                   "With --partial: the paper's sliding window with this slide (frames)")
      ->check(CLI::PositiveNumber);
  CLI::Option* candidates = query->add_option(
      "--candidates", query_opts.candidates,
      "Coarse-index candidates to rerank (default max(10k, 100, 2.5 sqrt(motions)))");
  CLI::Option* exact = query->add_flag(
      "--exact", query_opts.exact, "Skip the coarse index: rerank every motion passing --where");
  candidates->excludes(exact);
  query->add_flag("--path", query_opts.path, "Include alignment paths");
  query->add_flag("--reindex", query_opts.reindex,
                  "Reindex first if motions lack the current configuration's sequences");
  query->add_option("--shard", query_opts.shard,
                    "A sharded archive (DB ends in .shards): the shard of --id (0 = first listed)");
  query->add_flag("--partial-shards", query_opts.partial_shards,
                  "A sharded archive: answer from the shards that answer, marked partial");
  AddOutputFlags(query, &query_opts.output);

  mocapdb::cli::RebalanceOptions rebalance_opts;
  CLI::App* rebalance = app.add_subcommand(
      "rebalance", "Move each motion of a shard list to the shard its content hash maps to");
  rebalance->add_option("SHARDS", rebalance_opts.shards, "Shard list (NAME.shards)")->required();
  rebalance->add_flag("--dry-run", rebalance_opts.dry_run, "Count what would move; write nothing");
  AddOutputFlags(rebalance, &rebalance_opts.output);

  mocapdb::cli::ConfigOptions config_opts;
  CLI::App* config =
      app.add_subcommand("config", "Show the search configuration, or set a new one with flags");
  config->add_option("DB", config_opts.archive, "Archive file")->required();
  AddPrepareFlags(config, &config_opts.prepare);
  config->add_option("--summary", config_opts.summary, "Summary vectors: paa or statistics")
      ->check(CLI::IsMember({"paa", "statistics"}))
      ->group("Summary");
  config->add_option("--segments", config_opts.segments, "PAA segments")
      ->check(CLI::Range(1, 1024))
      ->group("Summary");
  config->add_flag("--default", config_opts.reset, "Back to the default configuration");
  AddOutputFlags(config, &config_opts.output);

  mocapdb::cli::ReindexOptions reindex_opts;
  CLI::App* reindex = app.add_subcommand(
      "reindex", "Prepare what the current configuration lacks and rebuild the coarse index");
  reindex->add_option("DB", reindex_opts.archive, "Archive file")->required();
  reindex->add_option("-j,--jobs", reindex_opts.jobs, "Preparation threads (default: all cores)")
      ->check(CLI::Range(0, 256));
  AddOutputFlags(reindex, &reindex_opts.output);

  mocapdb::cli::CheckOptions check_opts;
  CLI::App* check = app.add_subcommand(
      "check", "Verify an archive: integrity, blobs, stored preparations, the index");
  check->add_option("DB", check_opts.archive, "Archive file")->required();
  check->add_flag("--quick", check_opts.quick,
                  "Decode stored preparations without re-preparing every motion");
  check->add_flag("--sources", check_opts.sources,
                  "Also re-hash source files that still exist and warn when they changed");
  AddOutputFlags(check, &check_opts.output);

  mocapdb::cli::SqlOptions sql_opts;
  CLI::App* sql = app.add_subcommand(
      "sql", "Run SQL on the archive with similarity(), label(), labels() and similar() loaded");
  sql->add_option("DB", sql_opts.archive, "Archive file")->required();
  sql->add_option("SQL", sql_opts.sql, "One or more SQL statements")->required();
  sql->add_flag("--csv", sql_opts.csv, "Print CSV (with a header row) instead of a table");
  sql->add_flag("--write", sql_opts.write, "Allow statements that change the archive");
  AddOutputFlags(sql, &sql_opts.output);

  mocapdb::cli::ServeOptions serve_opts;
  CLI::App* serve = app.add_subcommand(
      "serve", "Browse, query and compare the archive in a web browser (localhost)");
  serve->add_option("DB", serve_opts.archive, "Archive file")->required();
  serve->add_option("--port", serve_opts.port, "TCP port (default 8080; 0 = any free port)");
  serve->add_option("--host", serve_opts.host,
                    "Address to listen on (default 127.0.0.1: this machine only)");
  serve->add_option("--web", serve_opts.web_dir,
                    "Folder of the front end (default: the built one)");
  serve->add_flag("--write", serve_opts.write,
                  "Open the archive writable (uploads may be imported)");
  serve->add_option("--max-upload-mb", serve_opts.max_upload_mb,
                    "Largest accepted upload in MB (default 16)");
  serve->add_option("--tokens", serve_opts.tokens,
                    "File of `TOKEN ROLE` lines (role read or write; token clear or "
                    "sha256:HEX); needed off the loopback; reloaded on SIGHUP");
  serve->add_option("--tls-cert", serve_opts.tls_cert, "PEM certificate: serve HTTPS");
  serve->add_option("--tls-key", serve_opts.tls_key, "PEM key of --tls-cert");
  serve->add_option("--cors-origin", serve_opts.cors_origin,
                    "One other origin whose pages may call the API (default: none)");
  serve->add_option("--query-sessions", serve_opts.query_sessions,
                    "Queries and comparisons run at once (default 2)");
  serve->add_option("--browse-sessions", serve_opts.browse_sessions,
                    "Listings and poses served at once (default 2)");
  serve->add_option("--query-threads", serve_opts.query_threads,
                    "Threads of one query (default 1: queries side by side, each on a "
                    "lower-priority thread; 0 = all cores)");
  serve->add_option("--max-query-seconds", serve_opts.max_query_seconds,
                    "A query running longer is cancelled with 503 (default 30)");
  serve->add_option("--max-k", serve_opts.max_k, "Largest k of a query (default 1000)");
  serve->add_option("--max-query-frames", serve_opts.max_query_frames,
                    "Longest query clip in frames (default 20000)");
  serve->add_flag("--no-request-log", serve_opts.quiet,
                  "Do not log each request on standard error");

  mocapdb::cli::RenderOptions render_opts;
  CLI::App* render = app.add_subcommand(
      "render", "Draw a query and its match: key poses and the local matrix (PNG or SVG)");
  render->add_option("DB", render_opts.archive, "Archive file")->required();
  render->add_option("--query", render_opts.query, "Stored motion (id or name) or a motion file")
      ->required();
  render->add_option("--frames", render_opts.frames, "Frames A:B of the query");
  render->add_option("--match", render_opts.match,
                     "Stored motion (id or name) to compare with (default: the best match)");
  render->add_option("--measure", render_opts.measure, "altk (default), dtw or amss")
      ->check(CLI::IsMember({"altk", "dtw", "amss"}));
  render->add_flag("--partial", render_opts.partial, "Match the best segment of the motion");
  render->add_option("--slide", render_opts.slide,
                     "Partial: sliding window step (0 = subsequence)");
  render->add_option("--what", render_opts.what, "poses, matrix or both (default)")
      ->check(CLI::IsMember({"poses", "matrix", "both"}));
  render->add_option("--poses", render_opts.poses, "Key poses in the strip (default 8)")
      ->check(CLI::Range(2, 32));
  render->add_option("--width", render_opts.width, "Picture width (default 1200)")
      ->check(CLI::Range(200, 8000));
  render->add_option("-o,--out", render_opts.out, "FILE.png or FILE.svg")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : mocapdb::cli::kExitUsage;
  }
  import_opts.sidecars = !no_sidecar;
  import_opts.parse.asf = asf;
  if (fps->count() > 0) import_opts.parse.scene_fps = import_opts.parse.amc_fps;

  if (import->parsed()) return mocapdb::cli::RunImport(import_opts);
  if (list->parsed()) return mocapdb::cli::RunList(list_opts);
  if (info->parsed()) return mocapdb::cli::RunInfo(info_opts);
  if (rm->parsed()) return mocapdb::cli::RunRemove(rm_opts);
  if (exp->parsed()) return mocapdb::cli::RunExport(export_opts);
  if (compare->parsed()) {
    if (compare_opts.slide > 0 && !compare_opts.partial) {
      std::fprintf(stderr, "mocapdb: --slide needs --partial\n");
      return mocapdb::cli::kExitUsage;
    }
    return mocapdb::cli::RunCompare(compare_opts);
  }
  if (demo->parsed()) return mocapdb::cli::RunDemoData(demo_opts);
  if (query->parsed()) {
    if (query_opts.slide > 0 && !query_opts.partial) {
      std::fprintf(stderr, "mocapdb: --slide needs --partial\n");
      return mocapdb::cli::kExitUsage;
    }
    return mocapdb::cli::RunQuery(query_opts);
  }
  if (config->parsed()) {
    // Any flag of the Preparation or Summary groups sets a new configuration.
    for (const CLI::Option* option : config->get_options()) {
      const std::string& group = option->get_group();
      if ((group == "Preparation" || group == "Summary") && option->count() > 0) {
        config_opts.set = true;
      }
    }
    return mocapdb::cli::RunConfig(config_opts);
  }
  if (reindex->parsed()) return mocapdb::cli::RunReindex(reindex_opts);
  if (check->parsed()) return mocapdb::cli::RunCheck(check_opts);
  if (sql->parsed()) {
    if (sql_opts.csv && sql_opts.output.json) {
      std::fprintf(stderr, "mocapdb: --csv and --json exclude each other\n");
      return mocapdb::cli::kExitUsage;
    }
    return mocapdb::cli::RunSql(sql_opts);
  }
  if (eval->parsed()) return mocapdb::cli::RunEval(eval_opts);
  if (rebalance->parsed()) return mocapdb::cli::RunRebalance(rebalance_opts);
  if (suggest->parsed()) return mocapdb::cli::RunSuggest(suggest_opts);
  if (serve->parsed()) return mocapdb::cli::RunServe(serve_opts);
  if (render->parsed()) {
    if (render_opts.slide > 0 && !render_opts.partial) {
      std::fprintf(stderr, "mocapdb: --slide needs --partial\n");
      return mocapdb::cli::kExitUsage;
    }
    return mocapdb::cli::RunRender(render_opts);
  }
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
