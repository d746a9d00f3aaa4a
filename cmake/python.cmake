# The Python module (python/, docs/python.md): DTEACH_PYTHON is on by default when pybind11 and
# the interpreter's headers are found.
#
# The interpreter defaults to Debian's /usr/bin/python3 because the module must be built against
# the Python whose numpy it runs with: a `python3` first on PATH may be another installation (here
# a pyenv 3.11 without numpy or pytest). Pass -DPython3_EXECUTABLE=... to choose another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Interpreter of the dteach Python module")
endif()
set(dteach_python_default OFF)
# A sanitized or fuzz build instruments the module too, which then needs the sanitizer runtime
# preloaded into the interpreter: the Python module is left out of those builds.
if(NOT DTEACH_SANITIZE AND NOT DTEACH_FUZZ)
  find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
  if(Python3_FOUND)
    find_package(pybind11 2.6 CONFIG QUIET)
    if(pybind11_FOUND)
      set(dteach_python_default ON)
    endif()
  endif()
endif()
option(DTEACH_PYTHON "Build the dteach Python module (pybind11) and its pytest suite" ${dteach_python_default})
if(DTEACH_PYTHON)
  find_package(Python3 COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 2.6 CONFIG REQUIRED)
  # Where `cmake --install` puts the package `dteach/`, relative to the prefix: the directory of
  # this interpreter's path for that prefix (Debian: lib/python3.X/dist-packages, which the system
  # python3 searches under /usr/local; elsewhere lib/python3.X/site-packages). An absolute path
  # (e.g. ${Python3_SITEARCH}) installs into that directory whatever the prefix.
  if(Python3_SITEARCH MATCHES "dist-packages")
    set(dteach_python_dir_default lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
  else()
    set(dteach_python_dir_default lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages)
  endif()
  set(DTEACH_PYTHON_INSTALL_DIR ${dteach_python_dir_default} CACHE STRING
      "Directory (relative to the prefix, or absolute) into which the Python package dteach/ is installed")
  message(STATUS "dteach Python module: ${Python3_EXECUTABLE} ${Python3_VERSION}, pybind11 ${pybind11_VERSION}, installed into ${DTEACH_PYTHON_INSTALL_DIR}")
elseif(NOT dteach_python_default)
  message(STATUS "dteach Python module: off (needs pybind11-dev and python3-dev; not in sanitizer or fuzz builds)")
endif()
