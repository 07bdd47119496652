# storage/: the archive behind one interface, in SQLite (the embedded default) or PostgreSQL
# (libpq). One file per idea; every .cc here.
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_library(XXHASH_LIBRARY xxhash REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET GLOBAL libpq)
file(GLOB MOCAPDB_STORAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(NOT MOCAPDB_STORAGE_SOURCES)
  return()
endif()
add_library(mocapdb_storage ${MOCAPDB_STORAGE_SOURCES})
target_include_directories(mocapdb_storage PRIVATE ${XXHASH_INCLUDE_DIR})
target_link_libraries(mocapdb_storage PUBLIC mocapdb_model PRIVATE SQLite::SQLite3 ${XXHASH_LIBRARY}
                      nlohmann_json::nlohmann_json PkgConfig::LIBPQ)
