// File: storage/put_kind_name.h
//
// PutKindName: the word the import summaries (the CLI's and Python's) give each PutKind of
// storage/archive.h: "inserted", "updated", "skipped".
#ifndef MOCAPDB_STORAGE_PUT_KIND_NAME_H_
#define MOCAPDB_STORAGE_PUT_KIND_NAME_H_

#include "storage/archive.h"

namespace mocapdb {

inline const char* PutKindName(PutKind kind) {
  switch (kind) {
    case PutKind::kInserted:
      return "inserted";
    case PutKind::kUpdated:
      return "updated";
    case PutKind::kSkipped:
      return "skipped";
  }
  return "?";
}

}  // namespace mocapdb

#endif  // MOCAPDB_STORAGE_PUT_KIND_NAME_H_
