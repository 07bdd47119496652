# mocapdb: a motion capture archive and similarity search engine.
# Layout and layering: ../shared/DESIGN.md. Each folder is one library target that links only
# downward: cli -> sql -> search -> storage, engine -> importers -> model.
cmake_minimum_required(VERSION 3.25)
project(mocapdb VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MOCAPDB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MOCAPDB_BUILD_TESTS "Build the GoogleTest suites" ON)
option(MOCAPDB_BUILD_BENCH "Build the benchmarks" ON)
option(MOCAPDB_WERROR "Treat warnings as errors" OFF)
option(MOCAPDB_FUZZ "Build the libFuzzer targets in fuzz/ (clang; scripts/fuzz.sh)" OFF)
option(MOCAPDB_BUILD_WEB "Bundle the browser view's front end (web/; needs npm)" ON)
# The Python package's extension module (python/; pybind11): ON, OFF, or AUTO = when pybind11
# and Python's headers are found.
set(MOCAPDB_BUILD_PYTHON AUTO CACHE STRING "Build the Python module (python/): ON, OFF or AUTO")
set_property(CACHE MOCAPDB_BUILD_PYTHON PROPERTY STRINGS ON OFF AUTO)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)  # the SQLite extension links the same libraries

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

add_compile_options(-Wall -Wextra -Wpedantic)
if(MOCAPDB_WERROR)
  add_compile_options(-Werror)
endif()
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  # Portable across the machines CI may use; -march=native would tie binaries to one CPU.
  add_compile_options(-O2)
endif()
if(MOCAPDB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(SQLite3 REQUIRED)
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(nlohmann_json 3.11 REQUIRED CONFIG)
find_package(CLI11 2.1 REQUIRED CONFIG)
find_package(flann 1.9 REQUIRED CONFIG)
find_package(Threads REQUIRED)
find_package(assimp 5.2 REQUIRED CONFIG)  # FBX, glTF, Collada (importers/assimp_*.cc)

# Where the reference data lives (tests and benchmarks read it; they never copy it).
set(MOCAPDB_SHARED_DATA "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder holding the reference motion capture data")

# Every folder's code is included as "folder/file.h" from the repository root.
set(MOCAPDB_ROOT_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR})

foreach(part model importers engine storage search sql cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()

if(NOT MOCAPDB_BUILD_PYTHON STREQUAL "OFF")
  add_subdirectory(python)
endif()

if(MOCAPDB_BUILD_WEB AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/web/CMakeLists.txt)
  add_subdirectory(web ${CMAKE_BINARY_DIR}/web-cmake)  # web/ of the build is the served folder
endif()

if(MOCAPDB_BUILD_TESTS)
  enable_testing()
  find_package(GTest 1.12 REQUIRED CONFIG)
  add_subdirectory(tests)
endif()
if(MOCAPDB_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(MOCAPDB_FUZZ OR MOCAPDB_BUILD_TESTS)
  add_subdirectory(fuzz)  # libFuzzer targets, or their CTest replays (fuzz/CMakeLists.txt)
endif()
