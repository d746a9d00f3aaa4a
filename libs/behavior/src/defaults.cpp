#include "dteach/behavior/defaults.hpp"

namespace dteach::behavior {

const recognizer::Params& default_recognizer_params() {
  static const recognizer::Params p = [] {
    recognizer::Params r;
    r.c1 = {8, 8, 4, 4, 2, 2, 1};
    r.a = 0.8;
    r.t1 = 0.1;
    r.t2 = 0.3;
    r.s = 0.1;
    r.e_v = 0.5;
    r.e_f = 0.5;
    r.dip = 1.0;
    return r;
  }();
  return p;
}

TeachingParams default_teaching_params() {
  TeachingParams p;
  p.recognizer = default_recognizer_params();
  return p;
}

PlaybackParams default_playback_params() {
  PlaybackParams p;
  p.recognizer = default_recognizer_params();
  return p;
}

}  // namespace dteach::behavior
