#include "storage/shard_set.h"

#include <libpq-fe.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <thread>
#include <tuple>

#include "storage/internal/pg_connection.h"

namespace mocapdb::storage {
namespace {

using internal::PgConnection;
using internal::PgError;
using internal::PgStatus;

std::string Trim(std::string_view s) {
  const size_t begin = s.find_first_not_of(" \t\r\n");
  if (begin == std::string_view::npos) return "";
  const size_t end = s.find_last_not_of(" \t\r\n");
  return std::string(s.substr(begin, end - begin + 1));
}

bool StartsWith(std::string_view s, std::string_view prefix) {
  return s.substr(0, prefix.size()) == prefix;
}

// Jump consistent hash (Lamping, Veach: "A Fast, Minimal Memory, Consistent Hash Algorithm").
int JumpHash(uint64_t key, int buckets) {
  int64_t b = -1, j = 0;
  while (j < buckets) {
    b = j;
    key = key * 2862933555777941757ULL + 1;
    j = static_cast<int64_t>(static_cast<double>(b + 1) * (static_cast<double>(1LL << 31) /
                                                           static_cast<double>((key >> 33) + 1)));
  }
  return static_cast<int>(b);
}

std::string Trimmed(const char* message) { return Trim(message == nullptr ? "" : message); }

}  // namespace

bool IsShardSetLocation(std::string_view location) {
  constexpr std::string_view kSuffix = ".shards";
  return location.size() > kSuffix.size() &&
         location.substr(location.size() - kSuffix.size()) == kSuffix;
}

Result<ShardSet> ReadShardSet(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return Status::NotFound(file.string(), "no such shard list");
  ShardSet set;
  set.file = file;
  std::map<std::string, int> seen;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string location = Trim(line);
    if (location.empty() || location[0] == '#') continue;
    const std::string place = file.string() + ":" + std::to_string(number);
    if (!StartsWith(location, "postgresql://") && !StartsWith(location, "postgres://") &&
        location.find('=') == std::string::npos) {
      return Status::InvalidArgument(place, "'" + location +
                                                "' is not a PostgreSQL location (a "
                                                "postgresql:// URI or a conninfo such as "
                                                "'host=a port=5432 dbname=mocap')");
    }
    if (auto it = seen.find(location); it != seen.end()) {
      return Status::InvalidArgument(
          place, "shard listed twice (line " + std::to_string(it->second) + ")");
    }
    seen[location] = number;
    set.locations.push_back(location);
  }
  if (set.locations.empty()) {
    return Status::InvalidArgument(file.string(),
                                   "lists no shard (one PostgreSQL location a line)");
  }
  return set;
}

int ShardOf(std::string_view content_hash, int shards) {
  uint64_t key = 0;
  for (size_t i = 0; i < content_hash.size() && i < 16; ++i) {
    const char c = content_hash[i];
    int digit = -1;
    if (c >= '0' && c <= '9') digit = c - '0';
    if (c >= 'a' && c <= 'f') digit = c - 'a' + 10;
    if (c >= 'A' && c <= 'F') digit = c - 'A' + 10;
    if (digit < 0) break;
    key = key << 4 | static_cast<uint64_t>(digit);
  }
  return JumpHash(key, shards);
}

std::vector<Result<ShardAnswer>> QueryShards(const std::vector<std::string>& locations,
                                             std::string_view sql,
                                             const std::vector<std::vector<ShardParam>>& params) {
  using Clock = std::chrono::steady_clock;
  const size_t n = locations.size();
  std::vector<Result<ShardAnswer>> out(n, Status::Internal("shards", "not run"));
  std::vector<std::optional<PgConnection>> connections(n);
  std::vector<std::string> names(n);
  std::vector<Clock::time_point> sent(n);
  std::vector<ShardAnswer> answers(n);
  const std::string statement(sql);
  // Connect to every shard at once (a thread per connection: libpq's connection start is
  // blocking), then send to every shard before reading any answer: the shards work at once.
  std::vector<Result<PgConnection>> connected;
  connected.reserve(n);
  for (size_t i = 0; i < n; ++i)
    connected.emplace_back(Status::Internal("shards", "no connection"));
  {
    std::vector<std::thread> threads;
    for (size_t i = 0; i < n; ++i) {
      threads.emplace_back(
          [&, i] { connected[i] = PgConnection::Connect(locations[i], &names[i]); });
    }
    for (std::thread& t : threads) t.join();
  }
  for (size_t i = 0; i < n; ++i) {
    Result<PgConnection>& conn = connected[i];
    if (!conn.ok()) {
      out[i] = conn.status();
      continue;
    }
    std::vector<const char*> values;
    std::vector<int> lengths, formats;
    for (const ShardParam& p : params[i]) {
      values.push_back(p.null ? nullptr : p.value.data());
      lengths.push_back(static_cast<int>(p.value.size()));
      formats.push_back(p.binary ? 1 : 0);
      answers[i].bytes_sent += static_cast<int64_t>(p.value.size());
    }
    answers[i].bytes_sent += static_cast<int64_t>(statement.size());
    sent[i] = Clock::now();
    if (PQsendQueryParams(conn->get(), statement.c_str(), static_cast<int>(values.size()), nullptr,
                          values.data(), lengths.data(), formats.data(), /*resultFormat=*/0) != 1) {
      out[i] = Status::IOError(names[i],
                               "could not send the query: " + Trimmed(PQerrorMessage(conn->get())));
      continue;
    }
    connections[i] = std::move(conn).value();
  }
  for (size_t i = 0; i < n; ++i) {
    if (!connections[i]) continue;
    PGconn* conn = connections[i]->get();
    Status failed;
    bool first = true;
    while (PGresult* r = PQgetResult(conn)) {
      if (first) {
        first = false;
        if (PQresultStatus(r) == PGRES_TUPLES_OK) {
          ShardAnswer& a = answers[i];
          for (int row = 0; row < PQntuples(r); ++row) {
            std::vector<std::optional<std::string>> cells;
            for (int c = 0; c < PQnfields(r); ++c) {
              if (PQgetisnull(r, row, c)) {
                cells.emplace_back();
              } else {
                cells.emplace_back(std::string(PQgetvalue(r, row, c), PQgetlength(r, row, c)));
                a.bytes_received += PQgetlength(r, row, c);
              }
            }
            a.rows.push_back(std::move(cells));
          }
        } else if (PQstatus(conn) == CONNECTION_BAD) {
          failed = Status::IOError(names[i],
                                   "the connection was lost: " + Trimmed(PQerrorMessage(conn)));
        } else {
          PgError error;
          const char* state = PQresultErrorField(r, PG_DIAG_SQLSTATE);
          const char* message = PQresultErrorField(r, PG_DIAG_MESSAGE_PRIMARY);
          error.sqlstate = state == nullptr ? "" : state;
          error.message = message == nullptr ? Trimmed(PQerrorMessage(conn)) : message;
          failed = PgStatus(error, names[i]);
        }
      }
      PQclear(r);
    }
    if (first && failed.ok()) {
      failed = Status::IOError(names[i], "no answer: " + Trimmed(PQerrorMessage(conn)));
    }
    answers[i].ms = std::chrono::duration<double, std::milli>(Clock::now() - sent[i]).count();
    if (failed.ok()) {
      out[i] = std::move(answers[i]);
    } else {
      out[i] = failed;
    }
  }
  return out;
}

}  // namespace mocapdb::storage

namespace mocapdb::storage {

Result<std::vector<MotionInfo>> ListShardedMotions(const std::filesystem::path& shards,
                                                   std::vector<Motion>* motions) {
  MOCAPDB_ASSIGN_OR_RETURN(ShardSet set, ReadShardSet(shards));
  std::vector<std::pair<MotionInfo, Motion>> all;
  for (const std::string& location : set.locations) {
    OpenOptions open;
    open.read_only = true;
    MOCAPDB_ASSIGN_OR_RETURN(Archive archive, Archive::Open(location, open));
    MOCAPDB_ASSIGN_OR_RETURN(std::vector<MotionInfo> infos, archive.List());
    for (MotionInfo& info : infos) {
      MOCAPDB_ASSIGN_OR_RETURN(Motion motion, archive.Load(info.id));
      all.emplace_back(std::move(info), std::move(motion));
    }
  }
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) {
    return std::tie(a.first.source, a.first.name, a.first.content_hash) <
           std::tie(b.first.source, b.first.name, b.first.content_hash);
  });
  // A motion on two shards (a rebalance stopped between a copy and its removal) counts once.
  all.erase(std::unique(all.begin(), all.end(),
                        [](const auto& a, const auto& b) {
                          return a.first.content_hash == b.first.content_hash;
                        }),
            all.end());
  std::vector<MotionInfo> infos;
  motions->clear();
  for (auto& [info, motion] : all) {
    infos.push_back(std::move(info));
    motions->push_back(std::move(motion));
  }
  return infos;
}

}  // namespace mocapdb::storage
