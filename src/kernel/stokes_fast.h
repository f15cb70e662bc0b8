/*
** More of the fast Stokes sums (kernel/stokes.h): their thread pool for other
** work, and their flop count for benchmarks.
*/
#ifndef RL_STOKES_FAST_H
#define RL_STOKES_FAST_H

#include <stddef.h>

#include "kernel/stokes.h"

/*
** Run fn(ctx, k) for k = 0 .. ntasks-1 on the threads of s, the caller's
** among them, and return when all are done. Tasks run in any order and
** concurrently, so each must touch only its own data; ntasks <= 65535.
** Returns 0, or -1 for too many tasks.
*/
typedef void (*rl_task_fn)(void *ctx, size_t k);
int rl_stokes_parallel(rl_stokes *s, size_t ntasks, rl_task_fn fn, void *ctx);

/* Floating-point operations rl_stokes_eval executes for n nodes (an FMA
   counts 2, sqrt and division 1 each), padding lanes included. */
double rl_stokes_flops(size_t n);

/* Flops of one symmetric pair (both nodes) and of one one-sided pair. */
#define RL_STOKES_FLOPS_SYM 151
#define RL_STOKES_FLOPS_ONE 91

#endif
