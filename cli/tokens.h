// File: cli/tokens.h
//
// The API tokens of `mocapdb serve --tokens FILE` (issue 22): a text file of `TOKEN ROLE` lines,
// the token in clear or as `sha256:<64 hex digits>` (the SHA-256 of the clear token, e.g.
// `printf %s TOKEN | sha256sum`), ROLE `read` or `write`; blank lines and lines starting with
// `#` are skipped. Only the SHA-256 digests are kept in memory; a presented token is hashed
// (OpenSSL's EVP SHA-256, not hand-written code) and compared with every stored digest in
// constant time (CRYPTO_memcmp, no early exit), so neither the timing nor the memory of the
// server tells a token.
//
// Thread safety: a TokenTable is an immutable value once loaded; Find is const and thread-safe.
#ifndef MOCAPDB_CLI_TOKENS_H_
#define MOCAPDB_CLI_TOKENS_H_

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "model/status.h"

namespace mocapdb::cli {

// What a request may do. kWrite includes everything kRead may.
enum class Role { kNone = 0, kRead = 1, kWrite = 2 };

// "read", "write" or "none".
std::string_view RoleName(Role role);

using TokenDigest = std::array<uint8_t, 32>;  // SHA-256

// SHA-256 of `text` (OpenSSL EVP). Thread-safe.
TokenDigest Sha256(std::string_view text);

// Clear tokens shorter than this are refused: a short token can be guessed despite the rate
// limit of failed attempts (auth.h).
inline constexpr size_t kMinTokenLength = 16;

class TokenTable {
 public:
  // Parses the text of a token file named `source` (for messages). Errors, all InvalidArgument
  // "<source>:<line>" with the fault, never with the token itself:
  //   "expected `TOKEN ROLE`, found 1 field" / "3 fields";
  //   "role must be read or write, got 'admin'";
  //   "a clear token needs at least 16 characters";
  //   "sha256: must be followed by 64 hex digits";
  //   "the same token as line 2";
  // and InvalidArgument "<source>: no tokens" for a file with no token line.
  static Result<TokenTable> Parse(std::string_view text, const std::string& source);
  // Reads and parses `path`: IOError "<path>: cannot read (No such file or directory)" and
  // Parse's errors.
  static Result<TokenTable> Load(const std::string& path);

  // The role of `token`; kNone when it matches no line. Cost: one SHA-256 and one 32-byte
  // constant-time comparison per stored token, whatever matches.
  Role Find(std::string_view token) const;
  size_t size() const { return entries_.size(); }

 private:
  struct Entry {
    TokenDigest digest;
    Role role;
  };
  std::vector<Entry> entries_;
};

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_TOKENS_H_
