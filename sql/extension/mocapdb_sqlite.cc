// The loadable SQLite extension libmocapdb_sqlite.so: the functions of sql/sqlite_functions.h for
// any program that loads extensions, e.g. `sqlite3 archive.db -cmd '.load PATH/libmocapdb_sqlite'`.
// SQLite derives the entry point sqlite3_mocapdbsqlite_init from the file name.
//
// The extension's code (storage, search) calls the system's libsqlite3 directly, so the host must
// use that same library (Debian's sqlite3 shell and Python's sqlite3 module do). A host with its
// own SQLite built in would hand us a connection of another library: the entry point detects that
// (the host's function table differs from libsqlite3's) and refuses with a message.
#include <sqlite3ext.h>
SQLITE_EXTENSION_INIT1

#include <string>

#include "sql/sqlite_functions.h"

namespace mocapdb::sql::internal {
const void* SystemCreateFunctionAddress();  // sql/extension/system_sqlite.cc
}

extern "C" __attribute__((visibility("default"))) int sqlite3_mocapdbsqlite_init(
    sqlite3* db, char** error, const sqlite3_api_routines* api) {
  SQLITE_EXTENSION_INIT2(api);
  if (reinterpret_cast<const void*>(api->create_function_v2) !=
      mocapdb::sql::internal::SystemCreateFunctionAddress()) {
    *error = sqlite3_mprintf(
        "libmocapdb_sqlite: the host program uses its own SQLite, not the system's libsqlite3; "
        "load the extension from a program linked with libsqlite3.so.0 (such as the sqlite3 "
        "shell) or use `mocapdb sql`");
    return SQLITE_ERROR;
  }
  const mocapdb::Status status = mocapdb::sql::RegisterSqlFunctions(db);
  if (!status.ok()) {
    *error = sqlite3_mprintf("libmocapdb_sqlite: %s", std::string(status.message()).c_str());
    return SQLITE_ERROR;
  }
  return SQLITE_OK;
}
