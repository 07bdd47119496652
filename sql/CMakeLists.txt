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

# The PostgreSQL extension (sql/postgres/): built when the server's headers are installed
# (postgresql-server-dev-15), as mocapdb.so with its control and SQL files beside it in the
# build tree; the `install_postgres_extension` target (and `cmake --install`) copies them where
# the server looks (pg_config --pkglibdir, --sharedir/extension).
find_program(MOCAPDB_PG_CONFIG pg_config PATHS /usr/lib/postgresql/15/bin)
if(MOCAPDB_PG_CONFIG)
  execute_process(COMMAND ${MOCAPDB_PG_CONFIG} --includedir-server
                  OUTPUT_VARIABLE pg_server_include OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${MOCAPDB_PG_CONFIG} --pkglibdir
                  OUTPUT_VARIABLE pg_pkglibdir OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${MOCAPDB_PG_CONFIG} --sharedir
                  OUTPUT_VARIABLE pg_sharedir OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
if(MOCAPDB_PG_CONFIG AND EXISTS "${pg_server_include}/postgres.h")
  add_library(mocapdb_postgres MODULE postgres/mocapdb_postgres.cc postgres/spi_reader.cc)
  # The server's headers are C: their warnings are not ours.
  target_include_directories(mocapdb_postgres SYSTEM PRIVATE ${pg_server_include})
  target_link_libraries(mocapdb_postgres PRIVATE mocapdb_search)
  set_target_properties(mocapdb_postgres PROPERTIES
    OUTPUT_NAME mocapdb PREFIX ""
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/postgres
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  # 0.2.0 has no script of its own: CREATE EXTENSION runs 0.1.0's, then the update to 0.2.0.
  foreach(file mocapdb.control mocapdb--0.1.0.sql mocapdb--0.1.0--0.2.0.sql)
    configure_file(postgres/${file} ${CMAKE_BINARY_DIR}/postgres/${file} COPYONLY)
  endforeach()
  set(MOCAPDB_POSTGRES_EXTENSION_DIR ${CMAKE_BINARY_DIR}/postgres CACHE INTERNAL "")
  add_custom_target(install_postgres_extension
    COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:mocapdb_postgres> ${pg_pkglibdir}/
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_BINARY_DIR}/postgres/mocapdb.control
            ${CMAKE_BINARY_DIR}/postgres/mocapdb--0.1.0.sql
            ${CMAKE_BINARY_DIR}/postgres/mocapdb--0.1.0--0.2.0.sql ${pg_sharedir}/extension/
    DEPENDS mocapdb_postgres
    COMMENT "Installing the mocapdb PostgreSQL extension into ${pg_pkglibdir}")
  install(TARGETS mocapdb_postgres LIBRARY DESTINATION ${pg_pkglibdir})
  install(FILES postgres/mocapdb.control postgres/mocapdb--0.1.0.sql
                postgres/mocapdb--0.1.0--0.2.0.sql
          DESTINATION ${pg_sharedir}/extension)
endif()
