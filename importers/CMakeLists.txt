# importers/: the readers and writers of motion files, one .cc per format or idea, over the
# motion model (model/). FBX, glTF and Collada go through assimp (Debian's libassimp-dev 5.2.5),
# kept behind importers/assimp_*.cc and internal/scene_*.cc.
#
# assimp's reader is never run on outside bytes in a process that matters: mocapdb_scene_reader
# (ParseScene and the wire format) is linked into the helper program mocapdb-scene-parse
# (scene_parse_main.cc), which ParseSceneIsolated (isolated_parse.h) starts per file. The helper
# is built into cli/ of the build tree, beside mocapdb (which looks beside itself first), and
# installed beside it; the library also knows the build tree's and the installed path.
include(GNUInstallDirs)
set(scene_reader_sources
    ${CMAKE_CURRENT_SOURCE_DIR}/assimp_reader.cc ${CMAKE_CURRENT_SOURCE_DIR}/internal/scene_motion.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/internal/scene_format.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/internal/motion_wire.cc)
add_library(mocapdb_scene_reader STATIC ${scene_reader_sources})
target_link_libraries(mocapdb_scene_reader PUBLIC mocapdb_model PRIVATE assimp::assimp)

add_executable(mocapdb-scene-parse ${CMAKE_CURRENT_SOURCE_DIR}/scene_parse_main.cc)
target_link_libraries(mocapdb-scene-parse PRIVATE mocapdb_scene_reader)
set_target_properties(mocapdb-scene-parse PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                                     ${CMAKE_BINARY_DIR}/cli)
install(TARGETS mocapdb-scene-parse RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

file(GLOB MOCAPDB_IMPORTER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/internal/*.cc)
list(REMOVE_ITEM MOCAPDB_IMPORTER_SOURCES ${scene_reader_sources}
     ${CMAKE_CURRENT_SOURCE_DIR}/scene_parse_main.cc)
add_library(mocapdb_importers ${MOCAPDB_IMPORTER_SOURCES})
target_link_libraries(mocapdb_importers PUBLIC mocapdb_model mocapdb_scene_reader
                      PRIVATE nlohmann_json::nlohmann_json assimp::assimp)
# Whatever links the importers can parse scenes: the helper is built with them.
add_dependencies(mocapdb_importers mocapdb-scene-parse)
set_source_files_properties(
  ${CMAKE_CURRENT_SOURCE_DIR}/isolated_parse.cc
  PROPERTIES COMPILE_DEFINITIONS
             "MOCAPDB_SCENE_PARSE_INSTALLED=\"${CMAKE_INSTALL_FULL_BINDIR}/mocapdb-scene-parse\";MOCAPDB_SCENE_PARSE_BUILT=\"$<TARGET_FILE:mocapdb-scene-parse>\""
)
