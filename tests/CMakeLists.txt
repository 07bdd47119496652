# One test executable per folder (tests/<folder>/*_test.cc), each linking that folder's target.
include(GoogleTest)

add_library(mocapdb_testing INTERFACE)
target_include_directories(mocapdb_testing INTERFACE ${MOCAPDB_ROOT_INCLUDE})
target_link_libraries(mocapdb_testing INTERFACE GTest::gtest_main GTest::gmock PkgConfig::LIBPQ)
target_compile_definitions(mocapdb_testing INTERFACE
  MOCAPDB_SHARED_DATA="${MOCAPDB_SHARED_DATA}"
  MOCAPDB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  MOCAPDB_BINARY_DIR="${CMAKE_BINARY_DIR}")

# The tests' own PostgreSQL cluster (tests/testing/test_archive.h): the CTest fixture "postgres"
# starts it before the first test that needs it and stops it after the last, whatever happened
# (scripts/test_postgres.sh). One folder per build tree, on a Unix socket only (no TCP port to
# collide on).
string(MD5 build_hash "${CMAKE_BINARY_DIR}")
string(SUBSTRING "${build_hash}" 0 10 build_hash)
set(MOCAPDB_TEST_PG_DIR "/tmp/mocapdb-pg-${build_hash}")
set(MOCAPDB_TEST_POSTGRES
    "postgresql:///postgres?host=${MOCAPDB_TEST_PG_DIR}/socket&port=5432&user=postgres")
add_test(NAME postgres_start
         COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/test_postgres.sh start ${MOCAPDB_TEST_PG_DIR})
add_test(NAME postgres_stop
         COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/test_postgres.sh stop ${MOCAPDB_TEST_PG_DIR})
# The extension goes where the server looks (pg_config --pkglibdir; needs root, as CI is). The
# server cannot load a sanitizer build's extension (a preloaded ASan runtime deadlocks the
# server's start in bindtextdomain), so a sanitizer build installs the one of a plain build
# of the same sources (scripts/test.sh makes it).
set(MOCAPDB_POSTGRES_EXTENSION_FROM "" CACHE PATH
    "A plain build tree whose mocapdb PostgreSQL extension the tests install (sanitizer builds)")
set(extension_build "")
if(MOCAPDB_SANITIZE)
  set(extension_build "${MOCAPDB_POSTGRES_EXTENSION_FROM}")
elseif(TARGET mocapdb_postgres)
  set(extension_build "${CMAKE_BINARY_DIR}")
endif()
if(extension_build)
  add_test(NAME postgres_install_extension
           COMMAND ${CMAKE_COMMAND} --build ${extension_build} --target install_postgres_extension)
  set_tests_properties(postgres_install_extension PROPERTIES FIXTURES_SETUP postgres)
endif()
set_tests_properties(postgres_start PROPERTIES FIXTURES_SETUP postgres)
set_tests_properties(postgres_stop PROPERTIES FIXTURES_CLEANUP postgres)
# Test executables whose tests run against both backends.
set(MOCAPDB_POSTGRES_TEST_PARTS storage search sql cli)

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
    if(part IN_LIST MOCAPDB_POSTGRES_TEST_PARTS)
      gtest_discover_tests(${part}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600
                           FIXTURES_REQUIRED postgres
                           ENVIRONMENT "MOCAPDB_TEST_POSTGRES=${MOCAPDB_TEST_POSTGRES}")
    else()
      gtest_discover_tests(${part}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
    endif()
  endif()
endforeach()

# `mocapdb serve` under load (issue 22; bench/cli/serve_load_bench.cc --check): 32 clients for
# 60 s on the Bandai archive, run on a plain build (timings under sanitizers mean nothing): the
# tree of MOCAPDB_POSTGRES_EXTENSION_FROM in a sanitizer build (scripts/test.sh builds
# serve_load_bench there), else this one. Serial, so that no other test shares the cores.
set(serve_load_build "")
if(MOCAPDB_SANITIZE)
  set(serve_load_build "${MOCAPDB_POSTGRES_EXTENSION_FROM}")
elseif(TARGET serve_load_bench AND TARGET mocapdb)
  set(serve_load_build "${CMAKE_BINARY_DIR}")
endif()
if(serve_load_build)
  add_test(NAME serve_load_bandai
           COMMAND ${serve_load_build}/bench/serve_load_bench
                   --mocapdb ${serve_load_build}/cli/mocapdb --check)
  set_tests_properties(serve_load_bandai PROPERTIES RUN_SERIAL TRUE TIMEOUT 600)
endif()
