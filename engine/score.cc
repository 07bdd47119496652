// Measure names: see score.h.
#include "engine/score.h"

namespace mocapdb::engine {

std::string_view MeasureName(Measure m) {
  switch (m) {
    case Measure::kAltk:
      return "altk";
    case Measure::kDtw:
      return "dtw";
    case Measure::kAmss:
      return "amss";
  }
  return "?";
}

}  // namespace mocapdb::engine
