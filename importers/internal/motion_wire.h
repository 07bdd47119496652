// File: importers/internal/motion_wire.h
//
// The bytes the parsing helper process (mocapdb-scene-parse) sends back to its parent
// (importers/isolated_parse.h): a Result<std::vector<Motion>> flattened to a private
// little-endian byte string. Both ends are built from the same sources on one machine, so the
// layout has no version and is never stored; the decoder still bounds every count by the bytes
// left, because the helper may have died half-way through a write. Stateless, thread-safe.
#ifndef MOCAPDB_IMPORTERS_INTERNAL_MOTION_WIRE_H_
#define MOCAPDB_IMPORTERS_INTERNAL_MOTION_WIRE_H_

#include <string>
#include <string_view>
#include <vector>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb::internal {

// Encodes an OK result's motions (name, source, format, skeleton, rate, frames, channels,
// positions, labels) or an error's code and message.
std::string EncodeMotions(const Result<std::vector<Motion>>& result);

// The result EncodeMotions was given. Corruption("<source_name>", "the parsing child sent
// N bytes that do not decode ...") when the bytes are cut short or malformed.
Result<std::vector<Motion>> DecodeMotions(std::string_view bytes, std::string_view source_name);

}  // namespace mocapdb::internal

#endif  // MOCAPDB_IMPORTERS_INTERNAL_MOTION_WIRE_H_
