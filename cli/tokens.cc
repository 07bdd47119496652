// API tokens of `mocapdb serve`: see tokens.h.
#include "cli/tokens.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

namespace mocapdb::cli {
namespace {

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// The whitespace-separated fields of `line`.
std::vector<std::string_view> Fields(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

}  // namespace

std::string_view RoleName(Role role) {
  switch (role) {
    case Role::kRead:
      return "read";
    case Role::kWrite:
      return "write";
    case Role::kNone:
      break;
  }
  return "none";
}

TokenDigest Sha256(std::string_view text) {
  TokenDigest digest{};
  unsigned int size = 0;
  // EVP_Digest with the default provider cannot fail for SHA-256 on a well-formed input.
  EVP_Digest(text.data(), text.size(), digest.data(), &size, EVP_sha256(), nullptr);
  return digest;
}

Result<TokenTable> TokenTable::Parse(std::string_view text, const std::string& source) {
  TokenTable table;
  std::vector<int> lines;  // the line of each entry, for duplicate messages
  int line_number = 0;
  size_t at = 0;
  while (at <= text.size()) {
    const size_t end = std::min(text.find('\n', at), text.size());
    const std::string_view line = text.substr(at, end - at);
    at = end + 1;
    ++line_number;
    const std::vector<std::string_view> fields = Fields(line);
    if (fields.empty() || fields[0].front() == '#') {
      if (end == text.size()) break;
      continue;
    }
    const std::string place = source + ":" + std::to_string(line_number);
    if (fields.size() != 2) {
      return Status::InvalidArgument(place, "expected `TOKEN ROLE`, found " +
                                                std::to_string(fields.size()) +
                                                (fields.size() == 1 ? " field" : " fields"));
    }
    Entry entry;
    if (fields[1] == "read") {
      entry.role = Role::kRead;
    } else if (fields[1] == "write") {
      entry.role = Role::kWrite;
    } else {
      return Status::InvalidArgument(
          place, "role must be read or write, got '" + std::string(fields[1]) + "'");
    }
    const std::string_view token = fields[0];
    constexpr std::string_view kPrefix = "sha256:";
    if (token.substr(0, kPrefix.size()) == kPrefix) {
      const std::string_view hex = token.substr(kPrefix.size());
      bool ok = hex.size() == 64;
      for (size_t i = 0; ok && i < 32; ++i) {
        const int hi = HexValue(hex[2 * i]), lo = HexValue(hex[2 * i + 1]);
        ok = hi >= 0 && lo >= 0;
        if (ok) entry.digest[i] = static_cast<uint8_t>(hi * 16 + lo);
      }
      if (!ok) return Status::InvalidArgument(place, "sha256: must be followed by 64 hex digits");
    } else {
      if (token.size() < kMinTokenLength) {
        return Status::InvalidArgument(place, "a clear token needs at least " +
                                                  std::to_string(kMinTokenLength) + " characters");
      }
      entry.digest = Sha256(token);
    }
    for (size_t i = 0; i < table.entries_.size(); ++i) {
      if (table.entries_[i].digest == entry.digest) {
        return Status::InvalidArgument(place, "the same token as line " + std::to_string(lines[i]));
      }
    }
    table.entries_.push_back(entry);
    lines.push_back(line_number);
    if (end == text.size()) break;
  }
  if (table.entries_.empty()) return Status::InvalidArgument(source, "no tokens");
  return table;
}

Result<TokenTable> TokenTable::Load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::IOError(path, std::string("cannot read (") + std::strerror(errno) + ")");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Status::IOError(path, "cannot read");
  return Parse(text.str(), path);
}

Role TokenTable::Find(std::string_view token) const {
  const TokenDigest digest = Sha256(token);
  Role found = Role::kNone;
  for (const Entry& entry : entries_) {
    // Every entry is compared, so the time does not depend on which one matches.
    const bool same = CRYPTO_memcmp(entry.digest.data(), digest.data(), digest.size()) == 0;
    found = same ? entry.role : found;
  }
  return found;
}

}  // namespace mocapdb::cli
