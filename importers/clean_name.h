// File: importers/clean_name.h
//
// Names as the archive keeps them (joint and marker names, motion names, label keys and values):
// valid UTF-8 without control characters, whatever bytes a file held. A damaged or old file
// (a C3D label with a flipped byte, a Latin-1 "Hüfte", a file name that is not UTF-8) must not
// make a name that SQLite stores but JSON cannot carry (issue 24: such a name ended a whole
// batch import). Stateless, thread-safe.
#ifndef MOCAPDB_IMPORTERS_CLEAN_NAME_H_
#define MOCAPDB_IMPORTERS_CLEAN_NAME_H_

#include <string>
#include <string_view>

#include "model/motion.h"

namespace mocapdb {

// `text` with each well-formed UTF-8 sequence kept, each byte that does not start one read as
// Latin-1 (0xE9 becomes "é"), and each control character (U+0000..U+001F, U+007F) replaced by
// '?'. Overlong forms, surrogates and code points above U+10FFFF are not well-formed. Text that
// is already clean is returned unchanged. Cost: O(size).
std::string CleanName(std::string_view text);

// CleanName applied to the motion's name, its joint names (repeats that cleaning makes get
// "_2", "_3", ... as the marker readers do) and its label keys and values. Cost: O(names).
void CleanNames(Motion* motion);

}  // namespace mocapdb

#endif  // MOCAPDB_IMPORTERS_CLEAN_NAME_H_
