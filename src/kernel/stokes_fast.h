/*
** Introspection of the fast Stokes sums (kernel/stokes.h), for benchmarks.
*/
#ifndef RL_STOKES_FAST_H
#define RL_STOKES_FAST_H

#include <stddef.h>

/* Floating-point operations rl_stokes_eval executes for n nodes (an FMA
   counts 2, sqrt and division 1 each), padding lanes included. */
double rl_stokes_flops(size_t n);

/* Flops of one symmetric pair (both nodes) and of one one-sided pair. */
#define RL_STOKES_FLOPS_SYM 151
#define RL_STOKES_FLOPS_ONE 91

#endif
