#pragma once
// GMOPT_DETAIL_COLD, after [[noreturn]] or at the start of a function's declaration: never inline it and lay it
// out away from the hot code. For the functions that build an error message and throw, so that the checks that
// call them on hot paths stay a compare and a branch. Not API.

#if defined(__GNUC__) || defined(__clang__)
#define GMOPT_DETAIL_COLD __attribute__((noinline, cold))
#else
#define GMOPT_DETAIL_COLD
#endif
