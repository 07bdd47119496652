// File: importers/assimp_writer.h
//
// Writing a stored motion as a scene through assimp 5.2.5 (issue 19): glTF 2.0 (.glb, or .gltf
// with its .bin) and FBX 7.5 (binary or ASCII), as an animated skeleton: every joint a node, a
// skin over all of them (a token triangle per joint, so that importers build an armature) and one
// animation.
//  - A motion with BVH channels: each joint's rest translation is its OFFSET; its keys are the
//    BVH translation (position channels replace the OFFSET) and rotation (the channels in file
//    order, as forward_kinematics.h), one key per frame.
//  - A motion of positions only (C3D, TRC, FBX/glTF imports, ASF/AMC): each joint's keys are its
//    position relative to its parent (its world position for a root), no rotation; a gap (NaN)
//    has no key, so readers interpolate across it.
// glTF is written in metres (the archive's centimetres / 100), FBX in centimetres
// (UnitScaleFactor 1), Y up: ParseScene reads either back to the same joint positions.
//
// FBX, checked (tests/importers/scene_real_data_test.cc, tests/cli/scene_export_test.cc):
//  - "fbx" is binary FBX 7.5: assimp 5.2.5's binary writer leaves out every nested-block
//    sentinel, so neither its own reader ("FBX-Tokenize ... block offset is out of range") nor
//    Blender 3.4 ("failed to read nested block sentinel") opens what it writes; its output is
//    completed by CompleteAssimpBinaryFbx (fbx_binary.h), which also sets the time mode to the
//    motion's rate. assimp reads the result back to the same positions and Blender 3.4 opens it
//    as an armature with one action at mocapdb's bone positions (Maya and Unreal read FBX
//    through the FBX SDK: not checked here, no such client on these machines).
//  - "fbx-ascii" is ASCII FBX 7.5, which assimp reads back but Blender does not ("ASCII FBX
//    files are not supported").
//  - assimp's FBX writer takes key times as seconds whatever mTicksPerSecond says (and the take's
//    LocalStop as whole seconds, truncated), so the scene is built with 1 tick per second and a
//    duration rounded up; its ASCII output always says time mode 24 Hz, so ParseScene takes the
//    rate of per-frame keys over the time mode when finer.
//
// Stateless, thread-safe (one Assimp::Exporter per call).
#ifndef MOCAPDB_IMPORTERS_ASSIMP_WRITER_H_
#define MOCAPDB_IMPORTERS_ASSIMP_WRITER_H_

#include <filesystem>
#include <string_view>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb {

// Writes frames [first, last] (0-based, inclusive) of `motion` to `path` as "glb" (one binary
// file), "gltf" (JSON, with its buffer in "<stem>.bin" beside it), "fbx" (binary FBX 7.5) or
// "fbx-ascii" (ASCII FBX 7.5). Errors:
//  - InvalidArgument for another format ("expected fbx, fbx-ascii, gltf or glb"), a motion
//    without joints, or a range outside the motion;
//  - IOError "<path>: assimp: <its message>" or "<path>: could not be written: <reason>" when
//    the file cannot be written; Internal from CompleteAssimpBinaryFbx (a defect).
// Cost: O(frames * joints) plus assimp's writer.
Status WriteScene(const Motion& motion, int first, int last, std::string_view format,
                  const std::filesystem::path& path);

}  // namespace mocapdb

#endif  // MOCAPDB_IMPORTERS_ASSIMP_WRITER_H_
