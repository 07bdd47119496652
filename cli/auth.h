// File: cli/auth.h
//
// Who may use `mocapdb serve` (issue 22): the tokens of cli/tokens.h, sent as
// `Authorization: Bearer TOKEN`, replaced as a whole on SIGHUP (Replace), and a limit on failed
// attempts per client address: after AuthOptions::max_failures wrong tokens within
// AuthOptions::window_seconds of the first, every request from that address gets 429 (even with
// a right token, so the limit is no oracle) until the window ends. A request without any
// Authorization header is not a failed attempt (a page asks for its token after its first 401).
// Without a token table every request gets the open role (the loopback default: read, or write
// with --write).
//
// Messages never contain a presented token.
//
// Thread safety: every method is thread-safe (one mutex; Check holds it for one SHA-256 and
// the constant-time comparisons, microseconds).
#ifndef MOCAPDB_CLI_AUTH_H_
#define MOCAPDB_CLI_AUTH_H_

#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include "cli/tokens.h"

namespace mocapdb::cli {

struct AuthOptions {
  int max_failures = 10;       // wrong tokens per client address within the window, >= 1
  double window_seconds = 60;  // from the first failure; then the address starts afresh
  size_t max_tracked = 10000;  // addresses remembered; expired ones are dropped beyond it
};

struct AuthDecision {
  Role role = Role::kNone;      // set when status is 200
  int status = 200;             // 200, 401 (no or wrong token) or 429 (too many failures)
  std::string error;            // the JSON error's text for 401 and 429
  bool failed_attempt = false;  // a wrong token (counted against the address; to be logged)
  int retry_after_seconds = 0;  // 429: when the address may try again
};

class Authenticator {
 public:
  using Clock = std::chrono::steady_clock;

  // `tokens` empty: no authentication, every request gets `open_role`.
  Authenticator(std::optional<TokenTable> tokens, Role open_role, AuthOptions options = {});

  // True when a token table is in use.
  bool enabled() const;
  size_t token_count() const;

  // The decision for a request from `client` (its address) with `authorization` (the header's
  // value, empty when absent) at `now`.
  AuthDecision Check(std::string_view authorization, const std::string& client,
                     Clock::time_point now = Clock::now());

  // Replaces the token table (SIGHUP): requests after the call see only the new tokens.
  void Replace(TokenTable tokens);

 private:
  struct Failures {
    int count = 0;
    Clock::time_point since;
  };
  void Prune(Clock::time_point now);

  mutable std::mutex mu_;
  std::optional<TokenTable> tokens_;
  Role open_role_;
  AuthOptions options_;
  std::map<std::string, Failures> failures_;
};

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_AUTH_H_
