// File: python/src/prepare_options.h
//
// engine::PrepareOptions from the Python arguments shared by prepare() and Archive.config():
// a preset name ("default": PrepareOptions{}, the measured default; "paper": PaperPreset();
// "positions": PositionsPreset()) or a PrepareOptionsKey text (what `mocapdb compare --json`
// prints as "configuration" and `mocapdb config` as "prepare"), which wins when given.
// InvalidInput "<place>: preset \"x\": expected default, paper or positions", or the key
// parser's message with context "<place>: key". Stateless, thread-safe.
#ifndef MOCAPDB_PYTHON_SRC_PREPARE_OPTIONS_H_
#define MOCAPDB_PYTHON_SRC_PREPARE_OPTIONS_H_

#include <optional>
#include <string>
#include <string_view>

#include "engine/prepare.h"
#include "python/src/errors.h"

namespace mocapdb::python {

inline engine::PrepareOptions PrepareOptionsFrom(std::string_view place, const std::string& preset,
                                                 const std::optional<std::string>& key) {
  if (key) {
    Result<engine::PrepareOptions> parsed = engine::ParsePrepareOptionsKey(*key);
    if (!parsed.ok()) throw StatusError(parsed.status().WithContext(std::string(place) + ": key"));
    return *parsed;
  }
  if (preset == "default") return engine::PrepareOptions{};
  if (preset == "paper") return engine::PaperPreset();
  if (preset == "positions") return engine::PositionsPreset();
  ThrowInvalid(place, "preset \"" + preset + "\": expected default, paper or positions");
}

}  // namespace mocapdb::python

#endif  // MOCAPDB_PYTHON_SRC_PREPARE_OPTIONS_H_
