// File: importers/internal/scene_motion.h
//
// From an assimp scene to motions (issue 19): which nodes are joints, the conversion of units and
// axes to the archive's (centimetres, Y up), and the sampling of each animation at a fixed rate
// (linear translation and scale, slerp rotation). The contract is ParseScene's
// (assimp_reader.h), which is its only caller besides the tests. Stateless, thread-safe.
#ifndef MOCAPDB_IMPORTERS_INTERNAL_SCENE_MOTION_H_
#define MOCAPDB_IMPORTERS_INTERNAL_SCENE_MOTION_H_

#include <string_view>
#include <vector>

#include "importers/assimp_reader.h"
#include "model/motion.h"
#include "model/status.h"

struct aiScene;

namespace mocapdb::internal {

// The motions of `scene`, one per animation; `format` is "fbx", "gltf" or "collada".
Result<std::vector<Motion>> SceneToMotions(const aiScene& scene, std::string_view source_name,
                                           std::string_view format,
                                           const SceneParseOptions& options);

}  // namespace mocapdb::internal

#endif  // MOCAPDB_IMPORTERS_INTERNAL_SCENE_MOTION_H_
