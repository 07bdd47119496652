# fuzz/: libFuzzer targets (clang only), one program per <name>_fuzz.cc, built with
# -DMOCAPDB_FUZZ=ON. scripts/fuzz.sh configures the build: it also passes
# -fsanitize=fuzzer-no-link in CMAKE_CXX_FLAGS so that the libraries under test carry coverage
# instrumentation, and MOCAPDB_SANITIZE=ON for AddressSanitizer and UndefinedBehaviorSanitizer.
# Each target links only the library it exercises (plus what that library needs).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MOCAPDB_FUZZ needs clang (libFuzzer); configure with CXX=clang++")
endif()

set(MOCAPDB_FUZZ_LINKS_bvh_reader mocapdb_importers)
set(MOCAPDB_FUZZ_LINKS_labels mocapdb_importers)
set(MOCAPDB_FUZZ_LINKS_importers mocapdb_importers)
set(MOCAPDB_FUZZ_LINKS_motion_filter mocapdb_storage mocapdb_importers)
set(MOCAPDB_FUZZ_LINKS_prepared_codec mocapdb_engine)

file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cc)
foreach(source ${fuzz_sources})
  get_filename_component(name ${source} NAME_WE)
  string(REGEX REPLACE "_fuzz$" "" part ${name})
  add_executable(${name} ${source})
  target_include_directories(${name} PRIVATE ${MOCAPDB_ROOT_INCLUDE})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${MOCAPDB_FUZZ_LINKS_${part}})
endforeach()
