// libFuzzer target: the whole import path (fuzz/import_path.h) on arbitrary bytes named as a
// glTF file, which reach assimp (FBX, glTF and Collada are told from the content) in the parsing
// helper process mocapdb-scene-parse of importers/isolated_parse.h (issue 19). What is checked is
// the parent's contract: whatever assimp does with the bytes (an error, a crash, a hang, a runaway
// allocation), the import ends in an OK result or an error naming the file, and the archive and
// the query stay sound. Coverage inside the helper does not reach libFuzzer (each input starts
// one), so this target guards the isolation, not assimp itself. Seeds: fuzz/corpus/scene_import (a
// hand-written glTF of two bones, a glb and an ASCII FBX that `mocapdb export` wrote of four
// frames of a procedural demo clip), with seeded mutants (fuzz/mutations.h) in the CI replay.
#include "fuzz/import_path.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mocapdb::fuzz::RunImportPath(data, size, "fuzz.gltf");
  return 0;
}
