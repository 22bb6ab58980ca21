# The Python module gmopt._gmopt, built into <build>/python/gmopt beside the package's Python files, so that
# PYTHONPATH=<build>/python imports it without installing. `pip install --no-build-isolation .` (setup.py) builds
# the same sources.
if(NOT Python3_FOUND)
  find_package(Python3 COMPONENTS Interpreter Development.Module REQUIRED)
endif()
find_package(pybind11 CONFIG REQUIRED)

set(GMOPT_PYTHON_PACKAGE_DIR "${CMAKE_CURRENT_BINARY_DIR}/gmopt")
pybind11_add_module(gmopt_python MODULE NO_EXTRAS src/module.cpp src/models.cpp src/solvers.cpp src/subproblem.cpp)
set_target_properties(gmopt_python PROPERTIES OUTPUT_NAME _gmopt LIBRARY_OUTPUT_DIRECTORY "${GMOPT_PYTHON_PACKAGE_DIR}")
target_link_libraries(gmopt_python PRIVATE gmopt::gmopt)
gmopt_set_warnings(gmopt_python)

foreach(f __init__.py __init__.pyi py.typed)
  configure_file(gmopt/${f} "${GMOPT_PYTHON_PACKAGE_DIR}/${f}" COPYONLY)
endforeach()

if(GMOPT_BUILD_TESTS)
  execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import pytest, numpy" RESULT_VARIABLE _gmopt_no_pytest
                  OUTPUT_QUIET ERROR_QUIET)
  if(NOT _gmopt_no_pytest EQUAL 0)
    message(FATAL_ERROR "GMOPT_BUILD_PYTHON with tests: ${Python3_EXECUTABLE} cannot import pytest and numpy "
                        "(Debian: python3-pytest python3-numpy; or -DPython3_EXECUTABLE=..., or -DGMOPT_BUILD_PYTHON=OFF)")
  endif()
  add_test(NAME python.pytest
           COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider "${PROJECT_SOURCE_DIR}/tests/python")
  set(_env "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}" "GMOPT_SHARED_DATA_DIR=${GMOPT_SHARED_DATA_DIR}")
  if(TARGET gmopt-solve)  # the tests compare with the command line's results
    list(APPEND _env "GMOPT_SOLVE=$<TARGET_FILE:gmopt-solve>")
  endif()
  set_tests_properties(python.pytest PROPERTIES ENVIRONMENT "${_env}")
endif()
