# cli/: the mocapdb executable. Commands live in mocapdb_cli_lib (testable); only main.cc
# includes CLI11 (it costs seconds of compile time per file, TOOLCHAIN.md).
file(GLOB MOCAPDB_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM MOCAPDB_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(mocapdb_cli_lib ${MOCAPDB_CLI_SOURCES})
target_link_libraries(mocapdb_cli_lib PUBLIC mocapdb_sql mocapdb_storage mocapdb_engine mocapdb_importers
                      nlohmann_json::nlohmann_json Threads::Threads)
add_executable(mocapdb main.cc)
target_link_libraries(mocapdb PRIVATE mocapdb_cli_lib CLI11::CLI11)
