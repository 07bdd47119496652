// `mocapdb demo-data DIR`: writes the procedural demo set (demo_motions.h) as BVH files, named so
// that `--labels '{dataset}_{content}_{style}_{take}'` labels them.
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/demo_motions.h"
#include "cli/exit_codes.h"
#include "cli/output.h"
#include "importers/bvh_writer.h"

namespace mocapdb::cli {

int RunDemoData(const DemoDataOptions& options) {
  namespace fs = std::filesystem;
  if (options.takes < 1 || options.takes > 100) {
    Status s =
        Status::InvalidArgument("--takes " + std::to_string(options.takes), "expected 1 to 100");
    return Fail(s);
  }
  std::error_code ec;
  fs::create_directories(options.folder, ec);
  if (ec) {
    Status s = Status::IOError(options.folder, ec.message());
    return Fail(s);
  }
  nlohmann::json files = nlohmann::json::array();
  int total_frames = 0;
  for (const DemoMotion& d : MakeDemoMotions(options.seed, options.takes)) {
    const fs::path path = fs::path(options.folder) / (d.motion.name + ".bvh");
    Status written = WriteOutput(WriteBvh(d.motion, 0, d.motion.frame_count - 1), path.string());
    if (!written.ok()) return Fail(written);
    total_frames += d.motion.frame_count;
    files.push_back({{"path", path.string()},
                     {"content", d.content},
                     {"style", d.style},
                     {"take", d.take},
                     {"frames", d.motion.frame_count}});
  }
  Status out;
  if (options.output.json) {
    out = WriteJson({{"folder", options.folder}, {"files", files}}, options.output.out);
  } else {
    out = WriteOutput("wrote " + std::to_string(files.size()) + " BVH files (" +
                          std::to_string(total_frames) + " frames) to " + options.folder + "\n",
                      options.output.out);
  }
  if (!out.ok()) return Fail(out);
  return kExitOk;
}

}  // namespace mocapdb::cli
