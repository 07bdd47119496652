// The system libsqlite3's own address of sqlite3_create_function_v2, compiled without
// sqlite3ext.h (whose macros would give the host's), for the check in mocapdb_sqlite.cc.
#include <sqlite3.h>

namespace mocapdb::sql::internal {

const void* SystemCreateFunctionAddress() {
  return reinterpret_cast<const void*>(&sqlite3_create_function_v2);
}

}  // namespace mocapdb::sql::internal
