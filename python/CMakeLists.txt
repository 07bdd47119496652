# python/: the extension module mocapdb._mocapdb (pybind11) over the library targets. Built when
# MOCAPDB_BUILD_PYTHON is ON, or AUTO and pybind11 with Python's headers is found. setup.py
# drives this build (target mocapdb_python) and packages the module with python/mocapdb/.
set(PYBIND11_FINDPYTHON ON)
# Debian's interpreter, the one its python3-numpy and python3-pybind11 serve, unless one is named
# (setup.py names the venv's); a python3 earlier on PATH (pyenv) would get a module it cannot use
# with Debian's numpy.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
if(MOCAPDB_BUILD_PYTHON STREQUAL "AUTO")
  find_package(Python 3.9 COMPONENTS Interpreter Development.Module QUIET)
  find_package(pybind11 2.10 CONFIG QUIET)
  if(NOT pybind11_FOUND OR NOT Python_FOUND)
    message(STATUS "python/: pybind11 or Python headers not found; the Python module is not built")
    return()
  endif()
else()
  find_package(Python 3.9 COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 2.10 CONFIG REQUIRED)
endif()
file(GLOB MOCAPDB_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
pybind11_add_module(mocapdb_python MODULE NO_EXTRAS ${MOCAPDB_PYTHON_SOURCES})
set_target_properties(mocapdb_python PROPERTIES OUTPUT_NAME _mocapdb)
target_include_directories(mocapdb_python PRIVATE ${MOCAPDB_ROOT_INCLUDE})
target_link_libraries(mocapdb_python PRIVATE mocapdb_sql mocapdb_search mocapdb_storage
                      mocapdb_engine mocapdb_importers mocapdb_model SQLite::SQLite3)
