# Each example is a docs snippet; building and running them (as tests) keeps the docs true.
foreach(example quickstart functor_model trws_custom_model trws_message_kernel subproblem_theorem)
  add_executable(example_${example} ${example}.cpp)
  target_link_libraries(example_${example} PRIVATE gmopt::gmopt)
  gmopt_set_warnings(example_${example})
  if(GMOPT_BUILD_TESTS)
    add_test(NAME example.${example} COMMAND example_${example})
  endif()
endforeach()
