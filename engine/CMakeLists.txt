# engine/: pure algorithms, no I/O and no SQLite (DESIGN.md). One file per idea; every .cc here.
find_package(TBB REQUIRED CONFIG)
file(GLOB MOCAPDB_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(mocapdb_engine ${MOCAPDB_ENGINE_SOURCES})
target_link_libraries(mocapdb_engine PUBLIC mocapdb_motion Eigen3::Eigen PRIVATE TBB::tbb Threads::Threads)
