// File: importers/asf_amc_reader.h
//
// The Acclaim ASF/AMC reader: an ASF skeleton file (:version, :name, :units with mass, length
// and angle, :documentation, :root with order/axis/position/orientation, :bonedata with one
// begin/end block per bone: id, name, direction, length, axis with its rotation order, dof and
// limits, then :hierarchy) and an AMC motion file (:FULLY-SPECIFIED, :DEGREES or :RADIANS, then
// per frame its number and one line per bone with the values of its dofs in dof order). The
// CMU Graphics Lab database is the main source. Both parsers take text (house rule 13); finding
// the .asf for an .amc is motion_files.h's job. Stateless and thread-safe.
//
// Forward kinematics (the ASF conventions, as the CMU viewer reads them):
//  - C = the bone's axis rotation, M = the dofs' rotation, each composed in its listed order
//    with the first listed applied first: axis "XYZ" gives C = Rz * Ry * Rx; dofs "rx ry rz"
//    give M = Rz(rz) * Ry(ry) * Rx(rx) (column vectors).
//  - The root: rotation R_root = C_root * M_root * C_root^-1 (C_root from :root orientation in
//    its axis order, M_root from the RX RY RZ values in `order`), position = the TX TY TZ values
//    (each replaces :root position on its axis).
//  - A bone with parent p: R = R_p * C * M * C^-1; its end = the parent's end (the root position
//    for children of the root) + R * direction * length. Translation dofs tx ty tz move the
//    bone's start by R_p * C * t. The dof `l` (length change) is NotSupported.
//
// Units: positions and offsets are in METRES. The ASF standard leaves the length unit open;
// CMU's files (Vicon BodyBuilder exports) store inches multiplied by `:units length`
// (0.45 in CMU: a stored 7.59 is 7.59 / 0.45 inches), so one stored unit is
// 0.0254 / length metres (AsfSkeleton::metres_per_unit()). Metres make CMU motions comparable
// with other archives after body-size normalisation and say plainly what the numbers are.
// Rotations in Motion::channels are in degrees whatever the file uses.
#ifndef MOCAPDB_IMPORTERS_ASF_AMC_READER_H_
#define MOCAPDB_IMPORTERS_ASF_AMC_READER_H_

#include <array>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb {

// One degree of freedom of an ASF bone or of the root (root's `order` TX TY TZ RX RY RZ).
enum class AsfDof { kRx, kRy, kRz, kTx, kTy, kTz, kL };

// One :bonedata block.
struct AsfBone {
  int id = 0;                                     // "id" (0 when absent)
  std::string name;                               // "name", unique
  std::array<double, 3> direction{0, 0, 0};       // unit vector in world axes at rest
  double length = 0;                              // in ASF length units (see metres_per_unit)
  std::array<double, 3> axis{0, 0, 0};            // axis angles in ASF angle units
  std::string axis_order = "XYZ";                 // rotation order of `axis`, e.g. "XYZ"
  std::vector<AsfDof> dofs;                       // in file order (the AMC value order)
  std::vector<std::pair<double, double>> limits;  // one (min, max) per dof when given
  int parent = -1;  // index into AsfSkeleton::bones, -1 for a child of the root
};

struct AsfSkeleton {
  std::string version;                           // ":version"
  std::string name;                              // ":name"
  std::string documentation;                     // ":documentation" text, lines joined by '\n'
  double mass = 1.0;                             // ":units mass"
  double length = 1.0;                           // ":units length" (CMU: 0.45)
  bool degrees = true;                           // ":units angle deg" (false: rad)
  std::vector<AsfDof> root_order;                // ":root order", the AMC root line's value order
  std::string root_axis = "XYZ";                 // ":root axis", rotation order of the orientation
  std::array<double, 3> root_position{0, 0, 0};  // ASF length units
  std::array<double, 3> root_orientation{0, 0, 0};  // ASF angle units
  // Bones in hierarchy order: every parent before its children (depth first, children in the
  // order :hierarchy lists them).
  std::vector<AsfBone> bones;

  // Metres per ASF length unit, 0.0254 / length (see the file comment).
  double metres_per_unit() const { return 0.0254 / length; }
  // Index in `bones` of the bone with this exact name, or -1.
  int FindBone(std::string_view name) const;
};

// Parses ASF text. Errors are InvalidArgument with the place "<source_name>:<line>": text
// before the first ':' keyword; a malformed number or a wrong count of numbers; a non-positive
// mass or length unit, an angle unit other than deg/rad; an unknown :root entry or a root axis
// that is not an order of XYZ; in :bonedata an entry outside begin/end, 'begin' inside a block,
// a block without 'end', a bone without a name, a repeated name or one named "root", a missing
// direction or length, a zero direction, a negative length, an axis order that is not a
// permutation of XYZ, an unknown or repeated dof, limits that do not match the dofs; in
// :hierarchy a line outside begin/end, an unknown bone, a bone with two parents, a bone not
// reached from the root; a missing :root, :bonedata or :hierarchy. NotSupported for the dof
// `l`. Unknown sections and unknown bone entries (bodymass, cofmass, ...) are skipped. The
// direction is normalised to unit length.
// Cost: O(bytes) (bones are looked up by name in a hash map).
Result<AsfSkeleton> ParseAsf(std::string_view text, std::string_view source_name);

// Tunables of ParseAmc.
struct AmcOptions {
  // Frames per second: AMC files do not store it. CMU captured at 120 Hz (the documented
  // default); some CMU trials are 60 or 180 Hz.
  double frame_rate_hz = 120.0;
};

// Parses AMC text against `skeleton`. On success the Motion has name = stem of `source_name`,
// source = `source_name`, format "asf/amc", skeleton: joint 0 "root" (channels from :root order:
// TX TY TZ -> X/Y/Zposition, RX RY RZ -> X/Y/Zrotation) and one joint per bone in
// skeleton.bones order at the bone's END point (parent = its parent bone's joint, or 0; offset =
// direction * length * metres_per_unit; channels = the bone's dofs as rotation/position
// ChannelTypes in dof order; end_site false); frame_rate_hz = options.frame_rate_hz;
// frame_count = the number of frames in the file; channels = the AMC values (rotations in
// degrees, translations in metres, bones absent from a frame are zeros); positions = world
// positions in metres by the forward kinematics above.
// NOTE: Motion::channels are ASF dof values (about each bone's C axes, moving the bone's own
// segment), not BVH joint rotations: ComputeWorldPositions (forward_kinematics.h) on them does
// not reproduce `positions`; a BVH exporter must convert them.
// Errors, InvalidArgument with "<source_name>:<line>": a non-positive frame rate
// (place "<source_name>"), a bone line before the first frame number, an unknown bone name, a
// bone twice in one frame, a wrong value count ("bone 'lfemur' has 2 values, expected 3"), a
// malformed or non-finite number, frame numbers that do not increase by one, no frames, more
// kept values (frames x (channels + 3 x joints)) than 8 per byte of text plus 10^6 (hostile
// input: many frame numbers without bone lines against a large skeleton).
// Cost: O(bytes + frames * (bones + dofs)); memory O(frames * (dofs + 3 * bones)), bounded by
// the text as above.
Result<Motion> ParseAmc(std::string_view text, std::string_view source_name,
                        const AsfSkeleton& skeleton, const AmcOptions& options = {});

}  // namespace mocapdb

#endif  // MOCAPDB_IMPORTERS_ASF_AMC_READER_H_
