# sql/: the search orchestration the CLI and the SQL functions share (an archive opened for
# search: configuration, stored sequences, coarse index, query pipeline). Every .cc here.
find_package(TBB REQUIRED CONFIG)
file(GLOB MOCAPDB_SQL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(mocapdb_sql ${MOCAPDB_SQL_SOURCES})
target_link_libraries(mocapdb_sql PUBLIC mocapdb_storage mocapdb_engine mocapdb_importers
                      PRIVATE TBB::tbb)
