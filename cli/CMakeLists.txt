# cli/: the mocapdb executable. Commands live in mocapdb_cli_lib (testable); only main.cc
# includes CLI11 (it costs seconds of compile time per file, TOOLCHAIN.md), and only
# web_server.cc includes cpp-httplib.
find_package(PkgConfig REQUIRED)
# Debian's cpp-httplib is the compiled split build (libcpp-httplib.so); its pkg-config flags
# (OpenSSL, zlib, brotli support) must match the library's, so they are taken as given.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET GLOBAL cairo)
# render frees fontconfig's caches at exit (pictures.h: ReleasePictureCaches).
pkg_check_modules(FONTCONFIG REQUIRED IMPORTED_TARGET GLOBAL fontconfig)
# serve's tokens are hashed with OpenSSL's SHA-256 (cli/tokens.cc); httplib's TLS uses it too.
find_package(OpenSSL REQUIRED)
file(GLOB MOCAPDB_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM MOCAPDB_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
add_library(mocapdb_cli_lib ${MOCAPDB_CLI_SOURCES})
target_link_libraries(mocapdb_cli_lib PUBLIC mocapdb_sql mocapdb_storage mocapdb_engine mocapdb_importers
                      nlohmann_json::nlohmann_json Threads::Threads
                      PRIVATE PkgConfig::HTTPLIB PkgConfig::CAIRO PkgConfig::FONTCONFIG PkgConfig::LIBPQ
                      OpenSSL::Crypto)
# Where `serve` finds the front end in a build tree (web/CMakeLists.txt builds it there).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/web_server.cc PROPERTIES
                            COMPILE_DEFINITIONS MOCAPDB_WEB_BUILD_DIR="${CMAKE_BINARY_DIR}/web")
add_executable(mocapdb main.cc)
target_link_libraries(mocapdb PRIVATE mocapdb_cli_lib CLI11::CLI11)
install(TARGETS mocapdb RUNTIME DESTINATION bin)
