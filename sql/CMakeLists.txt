# sql/: the search orchestration the CLI and the SQL functions share (an archive opened for
# search: configuration, stored sequences, coarse index, query pipeline) and the SQL surface
# over it (functions and the `similar` table). Every .cc here; sql/extension/ builds the
# loadable SQLite extension libmocapdb_sqlite.so from the same library.
file(GLOB MOCAPDB_SQL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(mocapdb_sql ${MOCAPDB_SQL_SOURCES})
target_link_libraries(mocapdb_sql PUBLIC mocapdb_search
                      PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json)

# A MODULE (dlopen-only) library: SQLite loads it by path; the static libraries above are built
# position-independent for it (top-level CMakeLists.txt).
add_library(mocapdb_sqlite MODULE extension/mocapdb_sqlite.cc extension/system_sqlite.cc)
target_link_libraries(mocapdb_sqlite PRIVATE mocapdb_sql SQLite::SQLite3)
set_target_properties(mocapdb_sqlite PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
