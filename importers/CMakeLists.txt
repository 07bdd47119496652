# The motion model (Status, Result, Skeleton, Motion): the bottom target every layer links.
add_library(mocapdb_motion status.cc motion.cc)
target_include_directories(mocapdb_motion PUBLIC ${MOCAPDB_ROOT_INCLUDE})
target_link_libraries(mocapdb_motion PUBLIC Eigen3::Eigen)

# The importers: every other .cc of this folder (one file per format or idea).
file(GLOB MOCAPDB_IMPORTER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM MOCAPDB_IMPORTER_SOURCES
     ${CMAKE_CURRENT_SOURCE_DIR}/status.cc ${CMAKE_CURRENT_SOURCE_DIR}/motion.cc)
if(MOCAPDB_IMPORTER_SOURCES)
  add_library(mocapdb_importers ${MOCAPDB_IMPORTER_SOURCES})
  target_link_libraries(mocapdb_importers PUBLIC mocapdb_motion PRIVATE nlohmann_json::nlohmann_json)
endif()
