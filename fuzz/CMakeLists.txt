# fuzz/: one fuzz target per <name>_fuzz.cc, built two ways.
# - With -DMOCAPDB_FUZZ=ON (clang; scripts/fuzz.sh): libFuzzer programs <name>_fuzz. fuzz.sh also
#   passes -fsanitize=fuzzer-no-link in CMAKE_CXX_FLAGS so that the libraries under test carry
#   coverage instrumentation, and MOCAPDB_SANITIZE=ON for AddressSanitizer and UBSan.
# - Otherwise, with the tests: replay programs <name>_replay (replay_main.cc), each registered
#   with CTest as fuzz_replay.<name> over its corpus, the matching files of ../shared/data and
#   seeded mutants of them, so every target compiles and runs in the test command (issues 16, 24).
# Each target links only the library it exercises (plus what that library needs).
set(MOCAPDB_FUZZ_LINKS_bvh_reader mocapdb_importers)
set(MOCAPDB_FUZZ_LINKS_labels mocapdb_importers)
set(MOCAPDB_FUZZ_LINKS_importers mocapdb_importers)
set(MOCAPDB_FUZZ_LINKS_motion_filter mocapdb_storage mocapdb_importers)
set(MOCAPDB_FUZZ_LINKS_prepared_codec mocapdb_engine)
set(MOCAPDB_FUZZ_LINKS_bvh_import mocapdb_search)
set(MOCAPDB_FUZZ_LINKS_c3d_import mocapdb_search)
set(MOCAPDB_FUZZ_LINKS_trc_import mocapdb_search)
set(MOCAPDB_FUZZ_LINKS_scene_import mocapdb_search)

# The replay's inputs beyond fuzz/corpus/<name>: "paths | extensions | mutants per file".
set(data ${MOCAPDB_SHARED_DATA})
set(MOCAPDB_REPLAY_bvh_reader "${data}/samples/bvh|.bvh|20")
set(MOCAPDB_REPLAY_labels "|*|20")
set(MOCAPDB_REPLAY_importers "|*|50")
set(MOCAPDB_REPLAY_motion_filter "|*|20")
set(MOCAPDB_REPLAY_prepared_codec "|*|50")
set(MOCAPDB_REPLAY_bvh_import "${data}/bandai-namco-1/data/dataset-1_walk_active_001.bvh;${data}/bandai-namco-1/data/dataset-1_bow_active_001.bvh|.bvh|12")
set(MOCAPDB_REPLAY_c3d_import "${data}/samples/c3d/C3DSamples|.c3d|3")
set(MOCAPDB_REPLAY_trc_import "${data}/samples/c3d/TRCSamples|.trc|25")
# The shared data holds no FBX or glTF: the corpus alone, 40 mutants of each (one helper process apiece).
set(MOCAPDB_REPLAY_scene_import "|*|40")

file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cc)
if(MOCAPDB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MOCAPDB_FUZZ needs clang (libFuzzer); configure with CXX=clang++")
  endif()
  foreach(source ${fuzz_sources})
    get_filename_component(name ${source} NAME_WE)
    string(REGEX REPLACE "_fuzz$" "" part ${name})
    add_executable(${name} ${source})
    target_include_directories(${name} PRIVATE ${MOCAPDB_ROOT_INCLUDE})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${name} PRIVATE ${MOCAPDB_FUZZ_LINKS_${part}})
  endforeach()
  return()
endif()

foreach(source ${fuzz_sources})
  get_filename_component(name ${source} NAME_WE)
  string(REGEX REPLACE "_fuzz$" "" part ${name})
  add_executable(${part}_replay ${source} replay_main.cc)
  target_include_directories(${part}_replay PRIVATE ${MOCAPDB_ROOT_INCLUDE})
  target_link_libraries(${part}_replay PRIVATE ${MOCAPDB_FUZZ_LINKS_${part}})
  string(REPLACE "|" ";" spec "${MOCAPDB_REPLAY_${part}}")
  list(GET spec -1 mutants)
  list(GET spec -2 extensions)
  list(REMOVE_AT spec -1 -2)
  set(args --mutants ${mutants})
  if(NOT extensions STREQUAL "*")
    list(APPEND args --ext ${extensions})
  endif()
  add_test(NAME fuzz_replay.${part}
           COMMAND ${part}_replay ${args} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${part} ${spec})
  set_tests_properties(fuzz_replay.${part} PROPERTIES TIMEOUT 600)
endforeach()
