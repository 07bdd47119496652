// File: importers/assimp_reader.h
//
// FBX (binary 7.x and ASCII), glTF 2.0 (.gltf with its buffers, .glb) and Collada (.dae) through
// assimp 5.2.5 (issue 19): each animation of the file becomes one Motion of joint world
// positions. Nothing of these formats is parsed here; this file loads the scene, and
// internal/scene_motion.h turns it into motions (skeleton, sampling, units and axes).
//
// Not safe on untrusted bytes in-process: assimp can crash, hang or allocate without bound on a
// malformed file. ParseMotion (motion_files.h) runs it in the helper program mocapdb-scene-parse
// through ParseSceneIsolated (isolated_parse.h); call it directly only in a process you can lose
// (that helper, a test).
//
// Usage:
//   MOCAPDB_ASSIGN_OR_RETURN(std::vector<Motion> motions,
//                            ParseSceneIsolated(bytes, "walk.fbx"));  // in the helper
#ifndef MOCAPDB_IMPORTERS_ASSIMP_READER_H_
#define MOCAPDB_IMPORTERS_ASSIMP_READER_H_

#include <string_view>
#include <vector>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb {

// Tunables of ParseScene.
struct SceneParseOptions {
  // Sampling rate, frames per second; 0 (the default) takes the file's: FBX's time mode
  // (GlobalSettings TimeMode / CustomFrameRate), or the rate of its keys when they are baked
  // one per frame at a finer rate (assimp's FBX writer always says 24 Hz), snapped to a whole
  // number within 1e-4; else 30 (glTF and Collada store no rate).
  double frame_rate_hz = 0;
  // Whether files the scene names (a .gltf's buffers, textures) are read from disk beside
  // `source_name`. false (what the server's uploads use) makes any such file missing, so that
  // bytes from outside can never make the parser read the server's files.
  bool external_files = true;
};

// Parses a scene file and samples each of its animations. `source_name` is the file's path: a
// .gltf names its buffers relative to it, and those (only) are read from disk beside it.
// On success, one Motion per animation, in file order, each with:
//  - name: stem of `source_name`, "<stem>#<animation>" when the file holds several animations
//    ("<stem>#<index>" for an unnamed one); source = `source_name`; format "fbx", "gltf" or
//    "collada";
//  - skeleton: the nodes any animation of the file drives, the mesh bones, their ancestors up to
//    the armature root (a chain of undriven single-child nodes above it, such as Blender's
//    armature object and assimp's root, is not a joint but its transform applies), and the
//    undriven nodes below them that hold no mesh, camera or light (end sites, end_site = true
//    when they are leaves). Parents come before children. Offsets: rest-pose positions relative
//    to the parent, in archive units. No channels: positions are the data (the transforms may
//    carry scale, which BVH channels cannot).
//  - frames sampled at the rate above from the first key to the last key of the animation:
//    translation and scale keys interpolated linearly, rotation keys by slerp, values held
//    before the first and after the last key; nodes without keys in that animation hold their
//    rest transform.
//  - positions in centimetres, Y up: FBX by its UnitScaleFactor (centimetres per file unit) and
//    UpAxis/FrontAxis/CoordAxis; glTF and Collada from metres, Y up (assimp applies Collada's
//    <unit> and <up_axis>).
// The format is told from the content (internal/scene_format.h), else from the extension of
// `source_name` (.fbx, .gltf, .glb, .dae). Errors, all naming `source_name`:
//  - InvalidArgument "<source>: not an FBX, glTF or Collada file" when neither tells;
//  - InvalidArgument "<source>: assimp: <its message>" when assimp cannot read the file
//    (a truncated or malformed file);
//  - InvalidArgument "<source>: no animation (a mesh-only or static scene): nothing to import";
//  - InvalidArgument "<source>: animation 'Take 001' drives no node of the scene (channels
//    name Bone1, ...)" when no animation's channel names a node;
//  - InvalidArgument when an animation would need more than 2^28 position values.
// Cost: assimp's parse plus O(animations * frames * joints). Thread-safe (one assimp::Importer
// per call).
Result<std::vector<Motion>> ParseScene(std::string_view bytes, std::string_view source_name,
                                       const SceneParseOptions& options = {});

}  // namespace mocapdb

#endif  // MOCAPDB_IMPORTERS_ASSIMP_READER_H_
