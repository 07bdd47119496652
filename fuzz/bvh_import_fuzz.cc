// libFuzzer target: the whole import path (fuzz/import_path.h) on arbitrary bytes named as a
// BVH file: parse, prepare under the default and the canonical configuration, store into an
// in-memory archive, query. Seeds: fuzz/corpus/bvh_import and the Bandai Namco clips of
// ../shared/data, with seeded mutants of them (fuzz/mutations.h) in the CI replay.
#include "fuzz/import_path.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mocapdb::fuzz::RunImportPath(data, size, "fuzz.bvh");
  return 0;
}
