// A free TCP port of 127.0.0.1 for the servers a test starts (PostgreSQL clusters, mocapdb
// serve). Test-only.
#ifndef MOCAPDB_TESTS_TESTING_FREE_PORT_H_
#define MOCAPDB_TESTS_TESTING_FREE_PORT_H_

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

namespace mocapdb::testing {

// A TCP port of 127.0.0.1 free at the time of the call (the kernel's pick); 0 if none.
inline int FreePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  socklen_t length = sizeof(address);
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0) {
    port = ntohs(address.sin_port);
  }
  ::close(fd);
  return port;
}

}  // namespace mocapdb::testing

#endif  // MOCAPDB_TESTS_TESTING_FREE_PORT_H_
