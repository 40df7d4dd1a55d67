# The Python package: ccfm/_ccfm (pybind11) built next to the package's .py files
# in ${CMAKE_BINARY_DIR}/python, importable with PYTHONPATH=build/python.
set(PYBIND11_FINDPYTHON ON)
find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 CONFIG REQUIRED)
set(CCFM_PYTHON_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "")
# Installed beside the library, for Debian's /usr/bin/python3 (which `ccfm
# reproduce` runs with this directory on PYTHONPATH); relative to the prefix.
set(CCFM_PYTHON_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/ccfm/python CACHE STRING
    "Where cmake --install puts the ccfm Python package, relative to the prefix")

pybind11_add_module(_ccfm NO_EXTRAS _ccfm.cpp)  # NO_EXTRAS: no LTO (its serial-LTRANS notice is noise)
target_link_libraries(_ccfm PRIVATE ccfm::ccfm)
target_compile_options(_ccfm PRIVATE ${CCFM_WARNINGS})
set_target_properties(_ccfm PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CCFM_PYTHON_DIR}/ccfm)

file(GLOB CCFM_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ccfm/*.py)
add_custom_target(ccfm_python ALL
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CCFM_PYTHON_DIR}/ccfm
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CCFM_PY_SOURCES} ${CCFM_PYTHON_DIR}/ccfm/
  DEPENDS ${CCFM_PY_SOURCES} COMMENT "Copying the ccfm Python package")
add_dependencies(_ccfm ccfm_python)
install(TARGETS _ccfm LIBRARY DESTINATION ${CCFM_PYTHON_INSTALL_DIR}/ccfm)
install(FILES ${CCFM_PY_SOURCES} DESTINATION ${CCFM_PYTHON_INSTALL_DIR}/ccfm)

if(CCFM_BUILD_TESTS)
  add_test(NAME python.pytest COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.pytest PROPERTIES ENVIRONMENT "PYTHONPATH=${CCFM_PYTHON_DIR};MPLBACKEND=Agg" TIMEOUT 900
                       LABELS python)
endif()
