// File: storage/internal/postgres_schema.h
//
// Private to storage/: the archive's schema on PostgreSQL and its migrations. Everything lives
// in the schema `mocapdb` of the database (so users' own tables, and the SQL surface of the
// `mocapdb` extension, sit beside it without colliding): the same tables as the SQLite archive
// (schema.h), with PostgreSQL's types (bigint identities, double precision, bytea blobs stored
// uncompressed, text timestamps in ISO 8601 UTC, so that every field reads back as the SQLite
// archive's does). The version is meta.schema_version; the step list starts at v4, the SQLite
// archive's version of the same tables, and grows in step with it. Migrations run under a
// transaction-level advisory lock, so concurrent openers on many machines apply each step once.
#ifndef MOCAPDB_STORAGE_INTERNAL_POSTGRES_SCHEMA_H_
#define MOCAPDB_STORAGE_INTERNAL_POSTGRES_SCHEMA_H_

#include <string_view>

#include "model/status.h"
#include "storage/internal/pg_connection.h"

namespace mocapdb::storage::internal {

// The first argument of every advisory lock mocapdb takes ('moca'); the second names what is
// locked: 0 the schema, a configuration id its stored indexes.
inline constexpr int kPgAdvisoryLockClass = 0x6d6f6361;

// meta.schema_version of `conn`'s archive: 0 when the database has no mocapdb schema (or no
// meta table in it). InvalidArgument "<place>: not a mocapdb archive (...)" when schema
// mocapdb exists but its meta.format is not 'mocapdb-archive'.
Result<int> ReadPostgresSchemaVersion(const PgConnection& conn, std::string_view place);

// Creates or upgrades the archive to the current version (kCurrentSchemaVersion of schema.h),
// one transaction per step, each under the schema's advisory lock (a step another client
// applied meanwhile is skipped). REQUIRES: not inside a transaction; the role may CREATE in the
// database (only for steps still to apply).
Status MigratePostgresToCurrent(const PgConnection& conn, std::string_view place);

}  // namespace mocapdb::storage::internal

#endif  // MOCAPDB_STORAGE_INTERNAL_POSTGRES_SCHEMA_H_
