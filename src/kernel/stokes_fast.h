/*
** The Stokes sums the stepper uses: the sums of kernel/stokes.h, each pair
** once for both nodes, vectorised, on a thread pool. Deterministic: the
** result does not depend on the pool's thread count (fixed summation order).
*/
#ifndef RL_STOKES_FAST_H
#define RL_STOKES_FAST_H

#include <stddef.h>

#include "util/err.h"
#include "util/pool.h"

typedef struct rl_stokes rl_stokes;

/* Sums of up to nmax nodes on the threads of pool (borrowed: it must
   outlive the sums). NULL when out of memory. */
rl_stokes *rl_stokes_new(size_t nmax, rl_pool *pool);
void rl_stokes_free(rl_stokes *s);
/* u and w at every one of n nodes (as rl_stokes_reference). */
int rl_stokes_eval(rl_stokes *s, size_t n, const double *x, const double *g,
                   const double *m, double eps, double mu, double *u, double *w,
                   rl_err *err);

/*
** The same sums split into nparts parts of consecutive row blocks (for MPI
** ranks, kernel/stokes_dist.h), bit-identical to rl_stokes_eval for any
** split. Part p computes u, w in full for the nodes [j0, j1) of
** rl_stokes_split (a function of n, nparts and p only; the parts' ranges
** are consecutive and cover 0..n-1, some may be empty):
**   rl_stokes_part_rows: the rows of its blocks, on the pool (every part at
**     once); u and w get the part's own nodes later, from the fold;
**   rl_stokes_part_fold: carry holds 6 doubles (u then w sums, not yet
**     divided by mu) for each node j0..n-1. On entry, for p > 0, the carry
**     the previous part returned (its tail from its own j1 on); on return,
**     u, w of nodes j0..j1-1 are final and carry from node j1 on is the
**     next part's input. Part 0 ignores the carry's content on entry.
*/
void rl_stokes_split(size_t n, int nparts, int part, size_t *j0, size_t *j1);
int rl_stokes_part_rows(rl_stokes *s, size_t n, const double *x, const double *g,
                        const double *m, double eps, double mu, int nparts, int part,
                        double *u, double *w, rl_err *err);
int rl_stokes_part_fold(rl_stokes *s, double *carry, rl_err *err);

/* Floating-point operations rl_stokes_eval executes for n nodes (an FMA
   counts 2, sqrt and division 1 each), padding lanes included. */
double rl_stokes_flops(size_t n);

/* Flops of one symmetric pair (both nodes) and of one one-sided pair. */
#define RL_STOKES_FLOPS_SYM 151
#define RL_STOKES_FLOPS_ONE 91

#endif
