# The browser front end of `mocapdb serve` (issue 8). Bundles web/src/main.js with three.js
# (from npm, pinned by package-lock.json) into ${CMAKE_BINARY_DIR}/web/app.js beside
# index.html and style.css, so ${CMAKE_BINARY_DIR}/web is the complete folder the server
# serves (`--web DIR`); nothing is fetched at run time. npm installs into
# ${CMAKE_BINARY_DIR}/web-build, never into the source tree. Needs node 18+ and npm 9+.

find_program(MOCAPDB_NPM npm)
if(NOT MOCAPDB_NPM)
  message(WARNING "web: npm not found, the browser view is not built (MOCAPDB_BUILD_WEB=OFF "
                  "silences this; Debian: apt-get install nodejs npm)")
  return()
endif()

set(web_source_dir ${CMAKE_CURRENT_SOURCE_DIR})
set(web_work_dir ${CMAKE_BINARY_DIR}/web-build)
set(web_out_dir ${CMAKE_BINARY_DIR}/web)
file(MAKE_DIRECTORY ${web_work_dir} ${web_out_dir})

file(GLOB web_scripts CONFIGURE_DEPENDS ${web_source_dir}/src/*.js)

# npm ci again only when the manifest or the lock file changes.
set(web_npm_stamp ${web_work_dir}/npm-ci.stamp)
add_custom_command(
  OUTPUT ${web_npm_stamp}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different
          ${web_source_dir}/package.json ${web_source_dir}/package-lock.json ${web_work_dir}
  COMMAND ${MOCAPDB_NPM} ci --no-audit --no-fund
  COMMAND ${CMAKE_COMMAND} -E touch ${web_npm_stamp}
  WORKING_DIRECTORY ${web_work_dir}
  DEPENDS ${web_source_dir}/package.json ${web_source_dir}/package-lock.json
  COMMENT "web: npm ci (three, esbuild)"
  VERBATIM)

# The sources stay in the tree, so esbuild finds the packages through NODE_PATH.
add_custom_command(
  OUTPUT ${web_out_dir}/app.js
  COMMAND ${CMAKE_COMMAND} -E env NODE_PATH=${web_work_dir}/node_modules
          ${web_work_dir}/node_modules/.bin/esbuild ${web_source_dir}/src/main.js
          --bundle --format=esm --minify --log-level=warning --outfile=${web_out_dir}/app.js
  DEPENDS ${web_npm_stamp} ${web_scripts}
  COMMENT "web: bundling app.js"
  VERBATIM)

set(web_static)
foreach(name index.html style.css)
  add_custom_command(
    OUTPUT ${web_out_dir}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy ${web_source_dir}/${name} ${web_out_dir}/${name}
    DEPENDS ${web_source_dir}/${name}
    VERBATIM)
  list(APPEND web_static ${web_out_dir}/${name})
endforeach()

add_custom_target(mocapdb_web ALL DEPENDS ${web_out_dir}/app.js ${web_static})

# The served files only: with add_subdirectory(web) CMake's own files (CMakeFiles/,
# cmake_install.cmake) share this folder.
install(DIRECTORY ${web_out_dir}/ DESTINATION share/mocapdb/web
        FILES_MATCHING PATTERN "*.js" PATTERN "*.html" PATTERN "*.css"
        PATTERN "CMakeFiles" EXCLUDE)
