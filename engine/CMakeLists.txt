# engine/: pure algorithms, no I/O and no SQLite (DESIGN.md). One file per idea; every .cc here.
find_package(TBB REQUIRED CONFIG)
# FLANN's headers include <lz4.h> and call into liblz4 (TOOLCHAIN.md); only coarse_index.cc
# includes FLANN, so both stay private to this target.
find_library(MOCAPDB_LZ4_LIBRARY NAMES lz4 REQUIRED)
file(GLOB MOCAPDB_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(mocapdb_engine ${MOCAPDB_ENGINE_SOURCES})
target_link_libraries(mocapdb_engine PUBLIC mocapdb_model Eigen3::Eigen PRIVATE TBB::tbb Threads::Threads
                      flann::flann_cpp ${MOCAPDB_LZ4_LIBRARY})
