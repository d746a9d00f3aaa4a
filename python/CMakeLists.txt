# The `dteach` Python package: the compiled extension `dteach._dteach` (pybind11, one source per
# concern, every one a thin layer over libs/) under a pure-Python `dteach/__init__.py` (dataclasses,
# structured arrays, to_pandas, _repr_html_). The build tree holds a usable package in
# ${CMAKE_CURRENT_BINARY_DIR} (PYTHONPATH=build/python, docs/python.md).
# NO_EXTRAS: no link-time optimization (the hot loops are in the static libraries, compiled
# without it like the CLI; LTO only slowed the link down).
pybind11_add_module(_dteach MODULE NO_EXTRAS
  src/module.cpp src/common.cpp src/logs.cpp src/recognizer.cpp src/param_sets.cpp src/scoring.cpp
  src/estimator.cpp src/sim.cpp src/tuning.cpp)
target_link_libraries(_dteach PRIVATE dteach::log dteach::recognizer dteach::scoring
  dteach::estimator dteach::sim dteach::tuning dteach::identification)
dteach_warnings(_dteach)
# pybind11's headers dominate each binding file's compile: one parse per unity batch.
set_target_properties(_dteach PROPERTIES UNITY_BUILD ${DTEACH_UNITY_BUILD})
# pybind11's headers trip -Wshadow and -Wconversion; they are not ours to fix.
target_compile_options(_dteach PRIVATE -Wno-shadow -Wno-conversion)
set(package_dir ${CMAKE_CURRENT_BINARY_DIR}/dteach)
set_target_properties(_dteach PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${package_dir})
set(package_sources __init__.py _logs.py _results.py)
foreach(f IN LISTS package_sources)
  configure_file(dteach/${f} ${package_dir}/${f} COPYONLY)
endforeach()
list(TRANSFORM package_sources PREPEND dteach/)
# `cmake --install build --component python` installs the package alone.
install(TARGETS _dteach LIBRARY DESTINATION ${DTEACH_PYTHON_INSTALL_DIR}/dteach COMPONENT python)
install(FILES ${package_sources} DESTINATION ${DTEACH_PYTHON_INSTALL_DIR}/dteach COMPONENT python)
target_compile_definitions(_dteach PRIVATE DTEACH_VERSION="${PROJECT_VERSION}")
