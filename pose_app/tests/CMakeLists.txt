find_package(GTest REQUIRED)
add_executable(test_pose_data test_pose_data.cpp test_pose_geometry.cpp)
target_link_libraries(test_pose_data PRIVATE pose_core GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(test_pose_data PRIVATE
  GMOPT_SHARED_DATA_DIR="${GMOPT_SHARED_DATA_DIR}" POSE_APP_EXE="$<TARGET_FILE:pose_app>")
add_dependencies(test_pose_data pose_app)
gmopt_set_warnings(test_pose_data)
gtest_discover_tests(test_pose_data DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
