# Warnings for gmopt's own targets only (PRIVATE): users of the INTERFACE target get none of our flags.
function(gmopt_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(GMOPT_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
