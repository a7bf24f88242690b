# The run report. Its page (report/web/: uPlot, three.js, the report's own script) is
# bundled by esbuild into one HTML template and compiled into this library, so kinefit
# needs no node and no network at run time. npm ci runs once per build directory (a
# stamp file), into the build directory: the source tree stays clean and build
# directories never share a half-installed node_modules.
find_program(KINEFIT_NODE node)
find_program(KINEFIT_NPM npm)
if(NOT KINEFIT_NODE OR NOT KINEFIT_NPM)
  message(FATAL_ERROR "kinefit's report page is built with node and npm (at build time only): run scripts/install-deps")
endif()

set(web_src ${PROJECT_SOURCE_DIR}/report/web)
set(web_bin ${CMAKE_CURRENT_BINARY_DIR}/web)
file(MAKE_DIRECTORY ${web_bin})
# The browser test takes playwright-core from here.
set(KINEFIT_WEB_MODULES ${web_bin}/node_modules CACHE INTERNAL "node_modules of the report's web build")

add_custom_command(
  OUTPUT ${web_bin}/npm-ci.stamp
  COMMAND ${CMAKE_COMMAND} -E copy ${web_src}/package.json ${web_src}/package-lock.json ${web_bin}
  # --ignore-scripts: esbuild's binary comes from its platform package, no install script needed.
  COMMAND ${KINEFIT_NPM} ci --ignore-scripts --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${web_bin}/npm-ci.stamp
  WORKING_DIRECTORY ${web_bin}
  DEPENDS ${web_src}/package.json ${web_src}/package-lock.json
  COMMENT "Installing the report page's npm packages (npm ci)"
  VERBATIM)

file(GLOB_RECURSE web_sources CONFIGURE_DEPENDS ${web_src}/src/*)
set(template_html ${web_bin}/report_template.html)
add_custom_command(
  OUTPUT ${template_html}
  COMMAND ${KINEFIT_NODE} ${web_src}/build.mjs --modules ${web_bin}/node_modules --out ${template_html}
  DEPENDS ${web_bin}/npm-ci.stamp ${web_src}/build.mjs ${web_sources}
  COMMENT "Bundling the report page (esbuild)"
  VERBATIM)

set(template_cc ${CMAKE_CURRENT_BINARY_DIR}/report_template.cc)
add_custom_command(
  OUTPUT ${template_cc}
  COMMAND ${CMAKE_COMMAND} -DIN=${template_html} -DOUT=${template_cc} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_template.cmake
  DEPENDS ${template_html} ${CMAKE_CURRENT_SOURCE_DIR}/embed_template.cmake
  COMMENT "Embedding the report page"
  VERBATIM)

# zlib: the page's numeric arrays are stored gzip-compressed (report_html.cc).
find_package(ZLIB REQUIRED)
kinefit_module(report SOURCES report_data.cc report_html.cc ${template_cc}
               DEPS ZLIB::ZLIB kinefit_ik kinefit_io kinefit_motion kinefit_kinematics kinefit_model kinefit_common
                    nlohmann_json::nlohmann_json fmt::fmt)
