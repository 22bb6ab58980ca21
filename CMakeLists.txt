cmake_minimum_required(VERSION 3.25)
project(gmopt VERSION 0.1.0 DESCRIPTION "Energy minimisation on discrete graphical models" LANGUAGES CXX)

# Everything beyond the library target is for gmopt's own developers: off when gmopt is a subproject.
option(GMOPT_BUILD_TESTS "Build gmopt's tests" ${PROJECT_IS_TOP_LEVEL})
option(GMOPT_BUILD_EXAMPLES "Build the examples (the docs' snippets)" ${PROJECT_IS_TOP_LEVEL})
option(GMOPT_BUILD_BENCH "Build the Google Benchmark programs" ${PROJECT_IS_TOP_LEVEL})
option(GMOPT_BUILD_TOOLS "Build the gmopt-solve command-line solver" ${PROJECT_IS_TOP_LEVEL})
option(GMOPT_BUILD_POSE_APP "Build the pose estimation application" ${PROJECT_IS_TOP_LEVEL})
option(GMOPT_INSTALL "Generate the install target" ${PROJECT_IS_TOP_LEVEL})
# The Python module (python/): on for the top-level build when pybind11 and a Python with numpy are found.
set(_gmopt_python_default OFF)
if(PROJECT_IS_TOP_LEVEL)
  find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
  find_package(pybind11 CONFIG QUIET)
  if(Python3_FOUND AND pybind11_FOUND)
    execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import numpy" RESULT_VARIABLE _gmopt_no_numpy
                    OUTPUT_QUIET ERROR_QUIET)
    if(_gmopt_no_numpy EQUAL 0)
      set(_gmopt_python_default ON)
    endif()
  endif()
endif()
option(GMOPT_BUILD_PYTHON "Build the Python module (pybind11, numpy)" ${_gmopt_python_default})
option(GMOPT_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
option(GMOPT_WERROR "Treat warnings as errors in gmopt's own targets" OFF)
# At -O1 (the sanitizer build) the compiler leaves Eigen's fixed-size expressions as calls, one per coefficient: a
# composite training scene spends most of its time in them. Forced inlining keeps every check the sanitizers make
# and runs the pose tests in about half the time.
option(GMOPT_INLINE_EIGEN "Force-inline Eigen's small-matrix code (for -O1 sanitizer builds)" OFF)
if(GMOPT_INLINE_EIGEN)
  add_compile_definitions("EIGEN_STRONG_INLINE=inline __attribute__((always_inline))")
endif()
set(GMOPT_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "The shared real data (MRF instances, LM-O) that tests and benchmarks read")

include(GNUInstallDirs)
find_package(ZLIB REQUIRED)

add_library(gmopt INTERFACE)
add_library(gmopt::gmopt ALIAS gmopt)
target_include_directories(gmopt INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(gmopt INTERFACE cxx_std_17)
target_link_libraries(gmopt INTERFACE ZLIB::ZLIB)

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(GmoptWarnings)

if(GMOPT_BUILD_TESTS)
  enable_testing()
endif()
if(GMOPT_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(GMOPT_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(GMOPT_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(GMOPT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(GMOPT_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(GMOPT_BUILD_POSE_APP AND EXISTS "${PROJECT_SOURCE_DIR}/pose_app/CMakeLists.txt")
  add_subdirectory(pose_app)
endif()

if(GMOPT_INSTALL)
  include(CMakePackageConfigHelpers)
  set(GMOPT_CMAKE_DIR "${CMAKE_INSTALL_DATADIR}/cmake/gmopt")
  install(TARGETS gmopt EXPORT gmoptTargets)
  install(DIRECTORY include/gmopt DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
  install(EXPORT gmoptTargets NAMESPACE gmopt:: DESTINATION "${GMOPT_CMAKE_DIR}")
  configure_package_config_file(cmake/gmoptConfig.cmake.in "${PROJECT_BINARY_DIR}/gmoptConfig.cmake"
    INSTALL_DESTINATION "${GMOPT_CMAKE_DIR}")
  write_basic_package_version_file("${PROJECT_BINARY_DIR}/gmoptConfigVersion.cmake"
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES "${PROJECT_BINARY_DIR}/gmoptConfig.cmake" "${PROJECT_BINARY_DIR}/gmoptConfigVersion.cmake"
    DESTINATION "${GMOPT_CMAKE_DIR}")
endif()
