find_package(GTest REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
include(GoogleTest)

set(GMOPT_TEST_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")

function(gmopt_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE gmopt::gmopt GTest::gtest_main nlohmann_json::nlohmann_json)
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_compile_definitions(${name} PRIVATE
    GMOPT_TEST_DATA_DIR="${GMOPT_TEST_DATA_DIR}"
    GMOPT_SHARED_DATA_DIR="${GMOPT_SHARED_DATA_DIR}")
  gmopt_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

gmopt_add_test(test_core test_graph.cpp test_model.cpp test_io.cpp test_reference_solvers.cpp)
gmopt_add_test(test_trws test_trws.cpp)
gmopt_add_test(test_qpbo test_qpbo.cpp)
gmopt_add_test(test_numerics test_numerics.cpp)
gmopt_add_test(test_move_making test_move_making.cpp)
gmopt_add_test(test_optimality test_optimality.cpp)
gmopt_add_test(test_real_instances test_real_instances.cpp)
gmopt_add_test(test_docs test_docs.cpp)
target_compile_definitions(test_docs PRIVATE GMOPT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Every solver against the exact optimum on random small models (property_check.cpp); CI runs a few thousand, the
# program takes --models 100000 for the full figures.
add_executable(property_check property_check.cpp)
target_link_libraries(property_check PRIVATE gmopt::gmopt)
target_include_directories(property_check PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
gmopt_set_warnings(property_check)
set(GMOPT_PROPERTY_MODELS 10000 CACHE STRING "Random models of the property check test")
add_test(NAME properties.random_models COMMAND property_check --models ${GMOPT_PROPERTY_MODELS} --seed 7)
set_tests_properties(properties.random_models PROPERTIES TIMEOUT 900)
if(TARGET gmopt-solve)
  add_dependencies(test_real_instances gmopt-solve)
  target_compile_definitions(test_real_instances PRIVATE GMOPT_SOLVE_EXE="$<TARGET_FILE:gmopt-solve>")
else()
  message(FATAL_ERROR "the tests need GMOPT_BUILD_TOOLS=ON (they run gmopt-solve)")
endif()

# Every public header compiles on its own (includes what it uses), with all warnings as errors, in C++17 and C++20.
file(GLOB_RECURSE GMOPT_PUBLIC_HEADERS RELATIVE "${PROJECT_SOURCE_DIR}/include" CONFIGURE_DEPENDS
     "${PROJECT_SOURCE_DIR}/include/gmopt/*.hpp")
foreach(std 17 20)
  set(sources "")
  foreach(header ${GMOPT_PUBLIC_HEADERS})
    string(MAKE_C_IDENTIFIER "${header}" id)
    set(src "${CMAKE_CURRENT_BINARY_DIR}/header_check/${std}/${id}.cpp")
    file(CONFIGURE OUTPUT "${src}" CONTENT "#include <${header}>\n#include <${header}>\n")
    list(APPEND sources "${src}")
  endforeach()
  add_library(gmopt_header_check_cxx${std} OBJECT ${sources})
  target_link_libraries(gmopt_header_check_cxx${std} PRIVATE gmopt::gmopt)
  set_target_properties(gmopt_header_check_cxx${std} PROPERTIES CXX_STANDARD ${std} CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  target_compile_options(gmopt_header_check_cxx${std} PRIVATE -Wall -Wextra -Wpedantic -Werror)
endforeach()

# Packaging: install gmopt into a scratch prefix and build consumers with find_package and add_subdirectory.
set(GMOPT_PKG_DIR "${CMAKE_CURRENT_BINARY_DIR}/packaging")
add_test(NAME packaging.install
  COMMAND ${CMAKE_COMMAND} --install "${PROJECT_BINARY_DIR}" --prefix "${GMOPT_PKG_DIR}/prefix")
set_tests_properties(packaging.install PROPERTIES FIXTURES_SETUP gmopt_installed)
foreach(kind find_package add_subdirectory)
  add_test(NAME packaging.${kind}
    COMMAND ${CMAKE_COMMAND}
      -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/packaging/${kind}
      -DCONSUMER_BINARY=${GMOPT_PKG_DIR}/${kind}
      -DPREFIX=${GMOPT_PKG_DIR}/prefix
      -DGMOPT_SOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
      -DGENERATOR=${CMAKE_GENERATOR}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/packaging/run_consumer.cmake)
  set_tests_properties(packaging.${kind} PROPERTIES TIMEOUT 300)
endforeach()
set_tests_properties(packaging.find_package PROPERTIES FIXTURES_REQUIRED gmopt_installed)

if(GMOPT_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# Two translation units that both include every header must link: a non-inline function or variable in a header
# would be defined twice.
file(CONFIGURE OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/odr/a.cpp"
     CONTENT "#include <gmopt/gmopt.hpp>\nint other();\nint main() { return other(); }\n")
file(CONFIGURE OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/odr/b.cpp"
     CONTENT "#include <gmopt/gmopt.hpp>\nint other() { return 0; }\n")
add_executable(gmopt_odr_check "${CMAKE_CURRENT_BINARY_DIR}/odr/a.cpp" "${CMAKE_CURRENT_BINARY_DIR}/odr/b.cpp")
target_link_libraries(gmopt_odr_check PRIVATE gmopt::gmopt)
add_test(NAME headers.link_twice COMMAND gmopt_odr_check)
