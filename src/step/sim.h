/*
** Time stepping of one or more rods in one Stokes flow: forward Euler for X
** and Rodrigues rotation of the frames (docs/model.md M19-M20). Every call that can fail takes an rl_err (may be NULL).
*/
#ifndef RL_SIM_H
#define RL_SIM_H

#include <signal.h>
#include <stddef.h>

#include "kernel/stokes_fast.h"
#include "rod/rod.h"
#include "util/err.h"

typedef struct rl_sim rl_sim;

typedef struct rl_sim_params {
  double mu;  /* viscosity */
  double eps; /* blob radius */
  double dt;  /* time step */
} rl_sim_params;

/* Work done so far. */
typedef struct rl_sim_stats {
  long steps;
  long flow_evaluations; /* Stokes sums */
} rl_sim_stats;

/*
** The sim borrows the rods: they must outlive it. NULL on bad parameters
** (mu, eps, dt finite and > 0; nrods >= 1; no rod twice) or no memory.
*/
rl_sim *rl_sim_new(const rl_sim_params *p, rl_rod *const *rods, size_t nrods, rl_err *err);
void rl_sim_free(rl_sim *sim);

rl_sim_params rl_sim_params_get(const rl_sim *sim);
double rl_sim_time(const rl_sim *sim);
long rl_sim_steps(const rl_sim *sim);
rl_sim_stats rl_sim_stats_get(const rl_sim *sim);
size_t rl_sim_nrods(const rl_sim *sim);
rl_rod *rl_sim_rod(const rl_sim *sim, size_t i);
size_t rl_sim_nodes(const rl_sim *sim); /* all rods */
int rl_sim_set_threads(rl_sim *sim, int nthreads, rl_err *err);
int rl_sim_threads(const rl_sim *sim);

/* Which Stokes sums a sim uses: the fast ones (kernel/stokes_fast.h, the
   default) or the plain reference loop (kernel/stokes.h), which benchmarks
   and tests compare against. */
typedef enum rl_sums { RL_SUMS_FAST, RL_SUMS_REFERENCE } rl_sums;
void rl_sim_set_sums(rl_sim *sim, rl_sums sums);

/* A hook that takes over the fast sums (the distributed ones of
   kernel/stokes_dist.h): called as rl_stokes_eval would be, with the sim's
   own sums object (on its thread pool) and every node in rod order. fn =
   NULL goes back to rl_stokes_eval. */
typedef int (*rl_sums_hook)(void *ctx, rl_stokes *s, size_t n, const double *x,
                            const double *g, const double *m, double eps, double mu,
                            double *u, double *w, rl_err *err);
void rl_sim_set_sums_hook(rl_sim *sim, rl_sums_hook fn, void *ctx);

/* The flag a signal handler sets to stop a run, or NULL for none: the sim
   checks it before every step and clears it when it stops for it. */
void rl_sim_set_interrupt(rl_sim *sim, volatile sig_atomic_t *flag);

/*
** Advance n steps. Stops early on RL_ECALLBACK, RL_EUNSTABLE (non-finite or
** exploding energy, or a node moving more than a segment in one step) or
** RL_EINTERRUPT; the state is that of the last completed step, and err
** says what happened.
*/
int rl_sim_step(rl_sim *sim, long n, rl_err *err);

/* Energy of the current state (total over rods; per_rod may be NULL or hold
   rl_sim_nrods entries). Cached until a rod changes (rl_rod_version). */
int rl_sim_energy(rl_sim *sim, rl_energy *total, rl_energy *per_rod, rl_err *err);

/* Velocity u and angular velocity w at every node of the current state, in
   rod order (rl_sim_nodes xyz triples each, read-only, valid until the
   state changes). NULL on a callback error. */
const double *rl_sim_velocities(rl_sim *sim, rl_err *err);
const double *rl_sim_angular_velocities(rl_sim *sim, rl_err *err);

#endif
