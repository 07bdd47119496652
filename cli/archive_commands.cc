// `mocapdb list`, `info`, `rm` and `export`: the commands that read or edit stored motions.
#include <algorithm>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/frame_range.h"
#include "cli/motion_json.h"
#include "cli/output.h"
#include "importers/assimp_writer.h"
#include "importers/bvh_writer.h"
#include "importers/positions_csv.h"
#include "storage/archive.h"

namespace mocapdb::cli {
namespace {

// "style=happy (0.82) tempo=fast (0.50)": suggested labels with their confidence.
std::string FormatSuggested(const MotionInfo& m) {
  std::string out;
  for (const auto& [key, s] : m.suggested) {
    if (!out.empty()) out += ' ';
    out += key + "=" + s.value + " (" + FormatNumber(s.confidence, 2) + ")";
  }
  return out;
}

std::string MotionsTable(const std::vector<MotionInfo>& motions) {
  // The "suggested" column only when a listed motion has a suggestion: the table of an archive
  // without suggestions is as before.
  const bool suggested = std::any_of(motions.begin(), motions.end(),
                                     [](const MotionInfo& m) { return !m.suggested.empty(); });
  std::vector<std::string> head = {"id",  "name",       "format", "frames",
                                   "fps", "duration_s", "joints", "labels"};
  if (suggested) head.push_back("suggested");
  Table table(head, {0, 3, 4, 5, 6});
  for (const MotionInfo& m : motions) {
    std::vector<std::string> row = {std::to_string(m.id),
                                    m.name,
                                    m.format,
                                    std::to_string(m.frame_count),
                                    FormatNumber(m.frame_rate_hz, 2),
                                    FormatNumber(m.duration_s, 2),
                                    std::to_string(m.joint_count),
                                    FormatLabels(m.labels)};
    if (suggested) row.push_back(FormatSuggested(m));
    table.AddRow(row);
  }
  return table.Render();
}

}  // namespace

int RunList(const ListOptions& options) {
  Result<Archive> archive = OpenArchiveForCommand(options.archive, /*writable=*/false);
  if (!archive.ok()) return Fail(archive.status());
  Result<std::vector<MotionInfo>> motions = archive->List(options.where);
  if (!motions.ok()) return Fail(motions.status());
  Status written;
  if (options.output.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const MotionInfo& m : *motions) out.push_back(MotionInfoJson(m));
    written = WriteJson(out, options.output.out);
  } else {
    std::string text = MotionsTable(*motions);
    text += std::to_string(motions->size()) + " motion" + (motions->size() == 1 ? "" : "s") + "\n";
    written = WriteOutput(text, options.output.out);
  }
  return written.ok() ? kExitOk : Fail(written);
}

int RunInfo(const InfoOptions& options) {
  Result<Archive> archive = OpenArchiveForCommand(options.archive, /*writable=*/false);
  if (!archive.ok()) return Fail(archive.status());
  Result<MotionInfo> info = archive->Resolve(options.motion);
  if (!info.ok()) return Fail(info.status());
  Result<Motion> motion = archive->Load(info->id);
  if (!motion.ok()) return Fail(motion.status());
  const Skeleton& skeleton = motion->skeleton;
  Status written;
  if (options.output.json) {
    nlohmann::json out = MotionInfoJson(*info);
    nlohmann::json joints = nlohmann::json::array();
    for (const Joint& j : skeleton.joints) {
      nlohmann::json channels = nlohmann::json::array();
      for (ChannelType c : j.channels) channels.push_back(std::string(ChannelTypeName(c)));
      joints.push_back({{"name", j.name},
                        {"parent", j.parent >= 0 ? nlohmann::json(skeleton.joints[j.parent].name)
                                                 : nlohmann::json(nullptr)},
                        {"offset", j.offset},
                        {"channels", channels},
                        {"end_site", j.end_site}});
    }
    out["skeleton"] = {{"id", info->skeleton_id},
                       {"channels", skeleton.channel_count()},
                       {"joints", std::move(joints)}};
    written = WriteJson(out, options.output.out);
  } else {
    std::string text;
    auto line = [&](const std::string& key, const std::string& value) {
      text += key + std::string(key.size() < 14 ? 14 - key.size() : 1, ' ') + value + "\n";
    };
    line("id", std::to_string(info->id));
    line("name", info->name);
    line("format", info->format);
    line("source", info->source);
    line("frames", std::to_string(info->frame_count));
    line("fps", FormatNumber(info->frame_rate_hz, 3));
    line("duration_s", FormatNumber(info->duration_s, 3));
    line("joints", std::to_string(info->joint_count) + " (" +
                       std::to_string(skeleton.channel_count()) + " channels, skeleton " +
                       std::to_string(info->skeleton_id) + ")");
    line("content_hash", info->content_hash);
    line("imported_at", info->imported_at);
    for (const auto& [key, value] : info->labels) line("label " + key, value);
    for (const auto& [key, s] : info->suggested) {
      line("suggested " + key, s.value + " (confidence " + FormatNumber(s.confidence, 2) + ", " +
                                   s.method + ", " + s.suggested_at + ")");
    }
    std::string names;
    for (const Joint& j : skeleton.joints) {
      if (!names.empty()) names += ' ';
      names += j.name;
    }
    line("joint names", names);
    written = WriteOutput(text, options.output.out);
  }
  return written.ok() ? kExitOk : Fail(written);
}

int RunRemove(const RemoveOptions& options) {
  Result<Archive> archive = OpenArchiveForCommand(options.archive, /*writable=*/true);
  if (!archive.ok()) return Fail(archive.status());
  // Resolve everything first: one unknown name removes nothing.
  std::vector<int64_t> ids;
  std::vector<MotionInfo> infos;
  for (const std::string& ref : options.motions) {
    Result<MotionInfo> info = archive->Resolve(ref);
    if (!info.ok()) return Fail(info.status());
    ids.push_back(info->id);
    infos.push_back(*info);
  }
  Status removed = archive->Remove(ids);
  if (!removed.ok()) return Fail(removed);
  Status written;
  if (options.output.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const MotionInfo& m : infos) out.push_back({{"id", m.id}, {"name", m.name}});
    written = WriteJson({{"removed", out}}, options.output.out);
  } else {
    std::string text;
    for (const MotionInfo& m : infos)
      text += "removed " + std::to_string(m.id) + " " + m.name + "\n";
    written = WriteOutput(text, options.output.out);
  }
  return written.ok() ? kExitOk : Fail(written);
}

int RunExport(const ExportOptions& options) {
  const bool scene = options.format == "fbx" || options.format == "fbx-ascii" ||
                     options.format == "gltf" || options.format == "glb";
  if (options.format != "bvh" && options.format != "csv" && options.format != "json" && !scene) {
    return Fail(Status::InvalidArgument("--format " + options.format,
                                        "expected bvh, csv, json, fbx, fbx-ascii, gltf or glb"));
  }
  if (scene && options.out.empty()) {
    // assimp writes files (a .gltf also writes its .bin beside it), never standard output.
    return Fail(Status::InvalidArgument("--format " + options.format, "needs -o FILE"));
  }
  Result<Archive> archive = OpenArchiveForCommand(options.archive, /*writable=*/false);
  if (!archive.ok()) return Fail(archive.status());
  Result<MotionInfo> info = archive->Resolve(options.motion);
  if (!info.ok()) return Fail(info.status());
  Result<Motion> motion = archive->Load(info->id);
  if (!motion.ok()) return Fail(motion.status());
  Result<std::pair<int, int>> range = ParseFrameRange(options.frames, motion->frame_count);
  if (!range.ok()) return Fail(range.status());
  const auto [first, last] = *range;
  if (scene) {
    const Status written = WriteScene(*motion, first, last, options.format, options.out);
    return written.ok() ? kExitOk : Fail(written);
  }
  std::string text;
  if (options.format == "bvh") {
    if (motion->channels.empty() || motion->skeleton.channel_count() == 0) {
      return Fail(Status::NotSupported(motion->name,
                                       "has no channels to export as BVH (a marker "
                                       "set); use --format csv or json"));
    }
    if (motion->format != "bvh") {
      // An AMC's channels are ASF dofs about each bone's own axis, not BVH rotations: written
      // as BVH they would describe another motion.
      return Fail(Status::NotSupported(
          motion->name, "is a " + motion->format +
                            " motion: its channels are not BVH rotations, so it cannot be "
                            "exported as BVH; use --format csv or json"));
    }
    text = WriteBvh(*motion, first, last);
  } else if (options.format == "csv") {
    text = WritePositionsCsv(*motion, first, last);
  } else {
    nlohmann::json joints = nlohmann::json::array();
    for (const Joint& j : motion->skeleton.joints) joints.push_back(j.name);
    nlohmann::json frames = nlohmann::json::array();
    for (int f = first; f <= last; ++f) {
      nlohmann::json row = nlohmann::json::array();
      for (int c = 0; c < motion->positions.cols(); ++c) row.push_back(motion->positions(f, c));
      frames.push_back(std::move(row));
    }
    nlohmann::json out = MotionInfoJson(*info);
    out["first_frame"] = first;
    out["last_frame"] = last;
    out["joint_names"] = std::move(joints);
    out["positions"] = std::move(frames);
    text = out.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  }
  Status written = WriteOutput(text, options.out);
  return written.ok() ? kExitOk : Fail(written);
}

}  // namespace mocapdb::cli
