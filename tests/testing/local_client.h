// An HTTP client for a `mocapdb serve` started by a test on this machine. Test-only.
#ifndef MOCAPDB_TESTS_TESTING_LOCAL_CLIENT_H_
#define MOCAPDB_TESTS_TESTING_LOCAL_CLIENT_H_

#include <httplib.h>

namespace mocapdb::testing {

// A client of 127.0.0.1:port that waits up to two minutes for an answer: httplib's default of
// 5 s is shorter than a partial DTW query of a sanitizer build on a loaded CI machine.
inline httplib::Client LocalClient(int port) {
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(120, 0);
  return client;
}

}  // namespace mocapdb::testing

#endif  // MOCAPDB_TESTS_TESTING_LOCAL_CLIENT_H_
