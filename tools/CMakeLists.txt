find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

add_executable(gmopt-solve gmopt_solve.cpp)
target_link_libraries(gmopt-solve PRIVATE gmopt::gmopt CLI11::CLI11 nlohmann_json::nlohmann_json)
gmopt_set_warnings(gmopt-solve)

if(GMOPT_INSTALL)
  install(TARGETS gmopt-solve)
endif()
