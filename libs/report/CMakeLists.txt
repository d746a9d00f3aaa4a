# `dteach report`: one self-contained interactive HTML page per run (docs/report.md). The page's
# script and style (src/page.js, src/page.css) and uPlot (the npm package scripts/setup installs
# into scripts/npm/node_modules) are compiled in. Without that package the library still builds
# and report::build_page refuses ("built without uPlot: run scripts/setup and reconfigure").
find_package(ZLIB REQUIRED)  # the packed full-resolution windows (src/encode.cpp)
set(dteach_uplot_dir ${PROJECT_SOURCE_DIR}/scripts/npm/node_modules/uplot)
set(dteach_uplot_files)
if(EXISTS ${dteach_uplot_dir}/dist/uPlot.iife.min.js)
  set(dteach_uplot_files ${dteach_uplot_dir}/dist/uPlot.iife.min.js ${dteach_uplot_dir}/dist/uPlot.min.css
      ${dteach_uplot_dir}/LICENSE ${dteach_uplot_dir}/package.json)
  set(DTEACH_HAVE_UPLOT ON CACHE INTERNAL "uPlot found for report pages")
else()
  message(STATUS "dteach report: no uPlot in scripts/npm/node_modules (run scripts/setup and "
                 "reconfigure); `dteach report` will refuse to run")
  set(dteach_uplot_dir "")
  set(DTEACH_HAVE_UPLOT OFF CACHE INTERNAL "uPlot found for report pages")
endif()
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/assets.cpp
  COMMAND ${CMAKE_COMMAND} -DPAGE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/src -DUPLOT_DIR=${dteach_uplot_dir}
          -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/assets.cpp -P ${PROJECT_SOURCE_DIR}/cmake/embed_report_assets.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/page.js ${CMAKE_CURRENT_SOURCE_DIR}/src/page.css
          ${dteach_uplot_files} ${PROJECT_SOURCE_DIR}/cmake/embed_report_assets.cmake
  COMMENT "Embedding the report page's script, style and uPlot")

dteach_add_library(report
  SOURCES src/decimate.cpp src/sources.cpp src/log_data.cpp src/page.cpp src/encode.cpp
          ${CMAKE_CURRENT_BINARY_DIR}/assets.cpp
  PUBLIC_DEPS dteach::scoring dteach::behavior dteach::log
  PRIVATE_DEPS nlohmann_json::nlohmann_json ZLIB::ZLIB)
target_include_directories(dteach_report PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
