# Warnings for gmopt's own targets only (PRIVATE): users of the INTERFACE target get none of our flags.
function(gmopt_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  # GCC before 13 reports its own AVX-512 intrinsics (_mm512_extractf64x4_pd, reached through Eigen's reductions
  # under -march=native on an AVX-512 machine) as "may be used uninitialized" (GCC bug 105593). The false positive
  # would make -Werror depend on the build machine's vector units; -Wuninitialized still reports certain cases.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
  if(GMOPT_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
