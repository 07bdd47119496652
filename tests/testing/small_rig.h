// Test helper: the k-th motion of a tiny 3-joint rig (Hips with a left and a right hip, 20 frames
// at 30 Hz, walking forward at a speed that grows with k, the left hip swaying), a joint layout no
// real file has, for the tests of queries across layouts (tests/search/search_session_test.cc,
// tests/sql/sql_functions_test.cc). Header-only.
#ifndef MOCAPDB_TESTS_TESTING_SMALL_RIG_H_
#define MOCAPDB_TESTS_TESTING_SMALL_RIG_H_

#include <cmath>
#include <string>

#include "model/motion.h"

namespace mocapdb::testing {

inline Motion SmallRigMotion(int k) {
  Motion small;
  small.name = "small_" + std::to_string(k);
  small.source = small.name + ".bvh";
  small.format = "bvh";
  small.frame_rate_hz = 30;
  small.frame_count = 20;
  small.skeleton.joints.push_back({"Hips", -1, {0, 0, 0}, {}, false});
  small.skeleton.joints.push_back({"LeftUpLeg", 0, {9, 0, 0}, {}, false});
  small.skeleton.joints.push_back({"RightUpLeg", 0, {-9, 0, 0}, {}, false});
  small.positions = PoseMatrix::Zero(20, 9);
  for (int f = 0; f < 20; ++f) {
    const float step = (1.0f + 0.3f * static_cast<float>(k)) * static_cast<float>(f);
    for (int j = 0; j < 3; ++j) small.positions(f, 3 * j + 2) = step;
    small.positions(f, 3) = 9 + std::sin(0.2f * static_cast<float>(f * (k + 1)));
    small.positions(f, 6) = -9;
  }
  return small;
}

}  // namespace mocapdb::testing

#endif  // MOCAPDB_TESTS_TESTING_SMALL_RIG_H_
