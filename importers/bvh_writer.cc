// BVH writer: see bvh_writer.h.
#include "importers/bvh_writer.h"

#include <charconv>
#include <vector>

#include "model/status.h"

namespace mocapdb {
namespace {

void AppendDouble(std::string* out, double v) {
  char buffer[32];
  if (v == 0) v = 0;  // "-0" reads back fine but is noise
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof(buffer), v);
  out->append(buffer, ptr);
}

void Indent(std::string* out, int depth) { out->append(static_cast<size_t>(depth), '\t'); }

struct Writer {
  const Skeleton& skeleton;
  std::vector<std::vector<int>> children;
  std::vector<int> order;  // joints in the order written (depth-first)
  std::string out;

  void WriteJoint(int j, int depth) {
    const Joint& joint = skeleton.joints[j];
    order.push_back(j);
    Indent(&out, depth);
    if (joint.end_site) {
      out += "End Site\n";
    } else {
      out += (joint.parent < 0 ? "ROOT " : "JOINT ");
      out += joint.name;
      out += '\n';
    }
    Indent(&out, depth);
    out += "{\n";
    Indent(&out, depth + 1);
    out += "OFFSET";
    for (double v : joint.offset) {
      out += ' ';
      AppendDouble(&out, v);
    }
    out += '\n';
    if (!joint.end_site) {
      Indent(&out, depth + 1);
      out += "CHANNELS ";
      out += std::to_string(joint.channels.size());
      for (ChannelType c : joint.channels) {
        out += ' ';
        out += ChannelTypeName(c);
      }
      out += '\n';
    }
    for (int child : children[j]) WriteJoint(child, depth + 1);
    Indent(&out, depth);
    out += "}\n";
  }
};

}  // namespace

std::string WriteBvh(const Motion& motion, int first, int last) {
  const Skeleton& skeleton = motion.skeleton;
  MOCAPDB_DCHECK(0 <= first && first <= last && last < motion.frame_count,
                 "WriteBvh: frame range outside the motion");
  MOCAPDB_DCHECK(motion.frame_rate_hz > 0, "WriteBvh: frame rate must be positive");
  const size_t per_frame = static_cast<size_t>(skeleton.channel_count());
  MOCAPDB_DCHECK(motion.channels.size() == per_frame * static_cast<size_t>(motion.frame_count),
                 "WriteBvh: channels must hold frame_count * channel_count values");
  MOCAPDB_DCHECK(skeleton.joint_count() > 0 && skeleton.joints[0].parent < 0,
                 "WriteBvh: joint 0 must be the root");

  Writer w{skeleton, std::vector<std::vector<int>>(skeleton.joints.size()), {}, {}};
  for (int j = 1; j < skeleton.joint_count(); ++j) {
    MOCAPDB_DCHECK(skeleton.joints[j].parent >= 0, "WriteBvh: only one root is supported");
    w.children[skeleton.joints[j].parent].push_back(j);
  }
  const size_t frames = static_cast<size_t>(last - first + 1);
  w.out.reserve(4096 + frames * per_frame * 12);
  w.out += "HIERARCHY\n";
  w.WriteJoint(0, 0);
  w.out += "MOTION\nFrames:\t";
  w.out += std::to_string(frames);
  w.out += "\nFrame Time:\t";
  AppendDouble(&w.out, 1.0 / motion.frame_rate_hz);
  w.out += '\n';

  // Where each written channel sits in a stored frame row.
  std::vector<size_t> source_index;
  source_index.reserve(per_frame);
  for (int j : w.order) {
    const size_t base = static_cast<size_t>(skeleton.channel_offset(j));
    for (size_t c = 0; c < skeleton.joints[j].channels.size(); ++c) {
      source_index.push_back(base + c);
    }
  }
  for (int f = first; f <= last; ++f) {
    const double* row = motion.channels.data() + per_frame * static_cast<size_t>(f);
    for (size_t c = 0; c < source_index.size(); ++c) {
      if (c) w.out += ' ';
      AppendDouble(&w.out, row[source_index[c]]);
    }
    w.out += '\n';
  }
  return std::move(w.out);
}

}  // namespace mocapdb
