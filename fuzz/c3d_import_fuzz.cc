// libFuzzer target: the whole import path (fuzz/import_path.h) on arbitrary bytes named as a
// C3D file: parse, prepare under the default and the canonical configuration, store into an
// in-memory archive, query. Seeds: fuzz/corpus/c3d_import and the C3D samples of
// ../shared/data, with seeded mutants of them (fuzz/mutations.h) in the CI replay.
#include "fuzz/import_path.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mocapdb::fuzz::RunImportPath(data, size, "fuzz.c3d");
  return 0;
}
