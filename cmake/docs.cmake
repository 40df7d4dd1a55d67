# The documentation site: Doxygen reads the public headers into XML, Sphinx (MyST
# Markdown, Breathe for that XML, autodoc for the Python package, sphinx-gallery
# for the tutorials, which it executes) builds build/docs/html with warnings as
# errors. docs/ is copied into the build tree first because sphinx-gallery writes
# its pages beside their sources.
find_program(CCFM_DOXYGEN doxygen)
set(CCFM_SPHINX_PYTHON /usr/bin/python3)
if(NOT CCFM_DOXYGEN)
  message(FATAL_ERROR "CCFM_BUILD_DOCS: doxygen not found (scripts/setup.sh --tests installs it)")
endif()
execute_process(COMMAND ${CCFM_SPHINX_PYTHON} -c "import sphinx, myst_parser, breathe, sphinx_gallery, furo"
                RESULT_VARIABLE sphinx_missing OUTPUT_QUIET ERROR_QUIET)
if(sphinx_missing)
  message(FATAL_ERROR "CCFM_BUILD_DOCS: Debian's Sphinx, MyST, Breathe, sphinx-gallery or furo is missing "
                      "for /usr/bin/python3 (scripts/setup.sh --tests installs them)")
endif()

set(docs_dir ${CMAKE_BINARY_DIR}/docs)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/docs/Doxyfile.in ${docs_dir}/Doxyfile @ONLY)
file(GLOB_RECURSE docs_sources CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/docs/*.md ${CMAKE_CURRENT_SOURCE_DIR}/docs/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/docs/*.txt ${CMAKE_CURRENT_SOURCE_DIR}/docs/*.png
     ${CMAKE_CURRENT_SOURCE_DIR}/include/ccfm/*.hpp)
add_custom_target(docs
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${docs_dir}/src ${docs_dir}/html
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/docs ${docs_dir}/src
  COMMAND ${CCFM_DOXYGEN} ${docs_dir}/Doxyfile
  COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CCFM_PYTHON_DIR} MPLBACKEND=Agg
          CCFM_BINARY=$<TARGET_FILE:ccfm_cli> CCFM_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
          CCFM_DOXYGEN_XML=${docs_dir}/doxygen/xml CCFM_VERSION=${PROJECT_VERSION}
          ${CCFM_SPHINX_PYTHON} -m sphinx -W --keep-going -q -b html -d ${docs_dir}/doctrees
          ${docs_dir}/src ${docs_dir}/html
  WORKING_DIRECTORY ${docs_dir}
  DEPENDS ${docs_sources}
  COMMENT "Building the documentation site into ${docs_dir}/html"
  VERBATIM)
add_dependencies(docs ccfm_cli ccfm_cli_full _ccfm)
