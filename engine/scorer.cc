// Measure dispatch: see scorer.h.
#include "engine/scorer.h"

#include <string>

namespace mocapdb::engine {

MatchScore ScoreSequences(Measure measure, const SequenceView& a, const SequenceView& b,
                          const ScoreOptions& options) noexcept {
  switch (measure) {
    case Measure::kAltk: {
      AltkOptions o = options.altk;
      o.want_path = o.want_path || options.want_path;
      return AltkScore(a, b, o);
    }
    case Measure::kDtw: {
      DtwOptions o = options.dtw;
      o.want_path = o.want_path || options.want_path;
      return DtwScore(a, b, o);
    }
    case Measure::kAmss: {
      AmssOptions o = options.amss;
      o.want_path = o.want_path || options.want_path;
      return AmssScore(a, b, o);
    }
  }
  return MatchScore{};
}

Result<Measure> ParseMeasure(std::string_view name) {
  for (Measure m : {Measure::kAltk, Measure::kDtw, Measure::kAmss}) {
    if (name == MeasureName(m)) return m;
  }
  return Status::InvalidArgument(
      "measure", "unknown measure \"" + std::string(name) + "\"; choose altk, dtw or amss");
}

}  // namespace mocapdb::engine
