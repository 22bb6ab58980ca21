#pragma once
// GMOPT_DETAIL_NO_UNROLL, before a loop: do not unroll it. Not API.
//
// Why: GCC unrolls loops of a short constant trip count completely before it vectorises, which turns the per-label
// loops of the message passes (L known at compile time) into scalar code; kept as a loop, it becomes a vector loop.
// GCC (8 on) and Clang read "#pragma GCC unroll"; other compilers get nothing (an unknown pragma would be a warning
// in a user's build).

#if defined(__clang__) || (defined(__GNUC__) && __GNUC__ >= 8)
#define GMOPT_DETAIL_NO_UNROLL _Pragma("GCC unroll 1")
#else
#define GMOPT_DETAIL_NO_UNROLL
#endif
