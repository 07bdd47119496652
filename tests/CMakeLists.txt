# One test executable per folder (tests/<folder>/*_test.cc), each linking that folder's target.
include(GoogleTest)

add_library(mocapdb_testing INTERFACE)
target_include_directories(mocapdb_testing INTERFACE ${MOCAPDB_ROOT_INCLUDE})
target_link_libraries(mocapdb_testing INTERFACE GTest::gtest_main GTest::gmock)
target_compile_definitions(mocapdb_testing INTERFACE
  MOCAPDB_SHARED_DATA="${MOCAPDB_SHARED_DATA}"
  MOCAPDB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  MOCAPDB_BINARY_DIR="${CMAKE_BINARY_DIR}")

# folder -> the targets its tests link
set(MOCAPDB_TEST_LINKS_model mocapdb_model)
set(MOCAPDB_TEST_LINKS_importers mocapdb_importers assimp::assimp)  # scene tests build aiScenes
set(MOCAPDB_TEST_LINKS_engine mocapdb_engine mocapdb_importers)
set(MOCAPDB_TEST_LINKS_storage mocapdb_storage mocapdb_importers)
set(MOCAPDB_TEST_LINKS_search mocapdb_search mocapdb_cli_lib)  # the demo motions (cli/demo_motions.h)
set(MOCAPDB_TEST_LINKS_sql mocapdb_sql mocapdb_cli_lib SQLite::SQLite3)  # cli: the demo motions
set(MOCAPDB_TEST_LINKS_cli mocapdb_cli_lib nlohmann_json::nlohmann_json PkgConfig::HTTPLIB PkgConfig::CAIRO)

foreach(part model importers engine storage search sql cli)
  file(GLOB part_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/*_test.cc)
  set(links_ok TRUE)
  foreach(t ${MOCAPDB_TEST_LINKS_${part}})
    if(NOT TARGET ${t})
      set(links_ok FALSE)
    endif()
  endforeach()
  if(part_tests AND links_ok)
    add_executable(${part}_tests ${part_tests})
    target_link_libraries(${part}_tests PRIVATE mocapdb_testing ${MOCAPDB_TEST_LINKS_${part}})
    if(part STREQUAL "cli" AND TARGET mocapdb)
      add_dependencies(${part}_tests mocapdb)  # end-to-end tests run the executable
    endif()
    if(part STREQUAL "cli" AND TARGET mocapdb_sqlite)
      # The sqlite3 shell tests load the extension; in a sanitizer build the shell needs the
      # sanitizer runtimes preloaded to load an instrumented library.
      add_dependencies(${part}_tests mocapdb_sqlite)
      find_program(MOCAPDB_SQLITE3_SHELL sqlite3)
      set(preload "")
      if(MOCAPDB_SANITIZE)
        execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                        OUTPUT_VARIABLE asan OUTPUT_STRIP_TRAILING_WHITESPACE)
        execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so
                        OUTPUT_VARIABLE ubsan OUTPUT_STRIP_TRAILING_WHITESPACE)
        set(preload "${asan}:${ubsan}")
      endif()
      target_compile_definitions(${part}_tests PRIVATE
        MOCAPDB_SQLITE3_SHELL="${MOCAPDB_SQLITE3_SHELL}"
        MOCAPDB_EXTENSION_PATH="$<TARGET_FILE:mocapdb_sqlite>"
        MOCAPDB_SANITIZER_PRELOAD="${preload}")
    endif()
    gtest_discover_tests(${part}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endforeach()
