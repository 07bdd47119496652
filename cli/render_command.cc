// `mocapdb render DB --query Q [--match M] -o FILE.png|svg`: the browser view's pictures without a
// browser (cli/pictures.h). The query is a stored motion (id or name) or a motion file, cut by
// --frames; the match is a stored motion, by default the query's best match under the archive's
// configuration (the same search as `mocapdb query -k 1`). The archive is only read.
#include <cstdio>
#include <filesystem>

#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/frame_range.h"
#include "cli/motion_json.h"
#include "cli/pair_comparison.h"
#include "cli/pictures.h"
#include "engine/scorer.h"
#include "importers/motion_files.h"
#include "search/search_session.h"

namespace mocapdb::cli {
namespace {

std::string Fixed(double v, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, v);
  return buffer;
}

}  // namespace

int RunRender(const RenderOptions& options) {
  Result<engine::Measure> measure = engine::ParseMeasure(options.measure);
  if (!measure.ok()) return Fail(measure.status().WithContext("--measure"));
  const std::filesystem::path out(options.out);
  if (out.extension() != ".png" && out.extension() != ".svg") {
    return Fail(Status::InvalidArgument("-o " + options.out, "give a .png or .svg file"));
  }
  Result<Archive> archive = OpenArchiveForCommand(options.archive, /*writable=*/false);
  if (!archive.ok()) return Fail(archive.status());
  search::SessionOptions session_options;
  session_options.writable = false;
  Result<search::SearchSession> session =
      search::SearchSession::Open(std::move(archive).value(), session_options);
  if (!session.ok()) return Fail(session.status());

  // The query clip: a file when one exists at that path, else a stored motion.
  Motion clip;
  int64_t query_id = 0;
  std::error_code ec;
  if (std::filesystem::is_regular_file(options.query, ec)) {
    Result<Motion> motion = ReadMotionFile(options.query);
    if (!motion.ok()) return Fail(motion.status());
    clip = std::move(motion).value();
  } else {
    Result<MotionInfo> info = session->archive().Resolve(options.query);
    if (!info.ok()) return Fail(info.status().WithContext("--query"));
    query_id = info->id;
    Result<Motion> motion = session->archive().Load(query_id);
    if (!motion.ok()) return Fail(motion.status());
    clip = std::move(motion).value();
  }
  int first = 0, last = clip.frame_count - 1;
  if (!options.frames.empty()) {
    Result<std::pair<int, int>> range = ParseFrameRange(options.frames, clip.frame_count);
    if (!range.ok()) return Fail(range.status());
    std::tie(first, last) = *range;
  }
  const bool whole_stored = query_id != 0 && options.frames.empty();
  std::shared_ptr<const engine::Prepared> prepared;
  if (whole_stored) {
    Result<std::shared_ptr<const engine::Prepared>> stored = session->StoredSequences(query_id);
    if (!stored.ok()) return Fail(stored.status());
    prepared = *stored;
  } else {
    Result<Motion> cut = SliceFrames(clip, first, last);
    if (!cut.ok()) return Fail(cut.status());
    Result<engine::Prepared> fresh = session->PrepareClip(*cut);
    if (!fresh.ok()) return Fail(fresh.status());
    prepared = std::make_shared<const engine::Prepared>(std::move(fresh).value());
  }
  engine::PartialOptions partial;
  if (options.slide > 0) {
    partial.mode = engine::PartialMode::kSlidingWindow;
    partial.slide = options.slide;
  }

  int64_t match_id = 0;
  if (!options.match.empty()) {
    Result<MotionInfo> info = session->archive().Resolve(options.match);
    if (!info.ok()) return Fail(info.status().WithContext("--match"));
    match_id = info->id;
  } else {
    search::QueryOptions q;
    q.measure = *measure;
    q.k = 1;
    q.partial = options.partial;
    q.partial_options = partial;
    Result<search::SearchResult> best = Status::Internal("render");
    if (query_id != 0) {
      best = session->QueryStored(query_id, whole_stored ? -1 : first, whole_stored ? -1 : last, q);
    } else {
      Result<Motion> cut = SliceFrames(clip, first, last);
      if (!cut.ok()) return Fail(cut.status());
      best = session->Query(*cut, q);
    }
    if (!best.ok()) return Fail(best.status());
    if (best->hits.empty()) {
      return Fail(Status::NotFound(ArchiveDisplayName(options.archive),
                                   "no motion to compare the query with"));
    }
    match_id = best->hits.front().motion_id;
  }
  Result<PairComparison> pair = ComparePair(*session, *prepared, first, match_id, *measure,
                                            options.partial ? &partial : nullptr, 400);
  if (!pair.ok()) return Fail(pair.status());
  Result<Motion> match = session->archive().Load(match_id);
  if (!match.ok()) return Fail(match.status());

  PictureInput input;
  input.query = &clip;
  input.match = &*match;
  input.pair = &*pair;
  input.title = std::string(engine::MeasureName(*measure)) + ": " + clip.name + " (frames " +
                std::to_string(first) + "-" + std::to_string(last) + ") vs " + match->name +
                ", score " + Fixed(pair->score.score, 4);
  if (pair->score.start_frame >= 0) {
    input.title += ", segment " + std::to_string(pair->score.start_frame) + "-" +
                   std::to_string(pair->score.end_frame);
  }
  PictureOptions picture;
  picture.poses = options.what != "matrix";
  picture.matrix = options.what != "poses";
  picture.pose_count = options.poses;
  picture.width = options.width;
  Status written = WritePicture(input, picture, out);
  ReleasePictureCaches();
  if (!written.ok()) return Fail(written);
  return kExitOk;
}

}  // namespace mocapdb::cli
