# importers/: the readers and writers of motion files, one .cc per format or idea, over the
# motion model (model/). FBX, glTF and Collada go through assimp (Debian's libassimp-dev 5.2.5),
# kept behind importers/assimp_*.cc and internal/scene_*.cc.
file(GLOB MOCAPDB_IMPORTER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/internal/*.cc)
if(MOCAPDB_IMPORTER_SOURCES)
  add_library(mocapdb_importers ${MOCAPDB_IMPORTER_SOURCES})
  target_link_libraries(mocapdb_importers PUBLIC mocapdb_model
                        PRIVATE nlohmann_json::nlohmann_json assimp::assimp)
endif()
