// File: importers/internal/scene_format.h
//
// Telling the scene formats read through assimp from their first bytes (issue 19), shared by
// DetectFormat (motion_files.h) and ParseScene (assimp_reader.h). Stateless, thread-safe.
#ifndef MOCAPDB_IMPORTERS_INTERNAL_SCENE_FORMAT_H_
#define MOCAPDB_IMPORTERS_INTERNAL_SCENE_FORMAT_H_

#include <string_view>

namespace mocapdb::internal {

// "fbx", "gltf" (JSON or binary .glb) or "collada" when the content says so, else "".
//  - FBX binary: the magic "Kaydara FBX Binary  \0"; FBX ASCII: a first line "; FBX" or the
//    key "FBXHeaderExtension:" within the first 4 KB;
//  - glb: the magic "glTF" followed by version 2; glTF JSON: first non-blank character '{' and
//    the key "asset" within the first 4 KB (a label sidecar has no "asset");
//  - Collada: "<COLLADA" within the first 4 KB of a text starting with '<'.
// Looks at no more than the first 4 KB.
std::string_view SceneFormatOf(std::string_view bytes);

}  // namespace mocapdb::internal

#endif  // MOCAPDB_IMPORTERS_INTERNAL_SCENE_FORMAT_H_
