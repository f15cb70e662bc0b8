/*
** Time stepping of one or more rods in one Stokes flow: forward Euler for X
** and Rodrigues rotation of the frames (model.md "Time step", Eq. 3.28-3.30).
*/
#ifndef RL_SIM_H
#define RL_SIM_H

#include <signal.h>
#include <stddef.h>

#include "rod/rod.h"

typedef struct rl_sim rl_sim;

typedef struct rl_sim_params {
  double mu;  /* viscosity, g um^-1 s^-1 */
  double eps; /* blob radius, um */
  double dt;  /* time step, s */
} rl_sim_params;

/*
** The sim borrows the rods: they must outlive it. NULL on bad parameters
** (mu, eps, dt must be finite and > 0; nrods >= 1; no rod twice) or no memory.
*/
rl_sim *rl_sim_new(const rl_sim_params *p, rl_rod *const *rods, size_t nrods);
void rl_sim_free(rl_sim *sim);

rl_sim_params rl_sim_params_get(const rl_sim *sim);
double rl_sim_time(const rl_sim *sim);
long rl_sim_steps(const rl_sim *sim);
size_t rl_sim_nrods(const rl_sim *sim);
rl_rod *rl_sim_rod(const rl_sim *sim, size_t i);
size_t rl_sim_nodes(const rl_sim *sim); /* all rods */
int rl_sim_set_threads(rl_sim *sim, int nthreads);
int rl_sim_threads(const rl_sim *sim);

/*
** Advance n steps. Stops early on RL_ECALLBACK, RL_EUNSTABLE (non-finite or
** exploding energy, or a node moving more than a segment in one step) or
** RL_EINTERRUPT (*rl_interrupt set); the state is that of the last completed
** step. rl_sim_error() then says what happened.
*/
int rl_sim_step(rl_sim *sim, long n);
const char *rl_sim_error(const rl_sim *sim);

/* Energy of the current state (total over rods; per_rod may be NULL or hold
   rl_sim_nrods entries). Cached until the state changes. */
int rl_sim_energy(rl_sim *sim, rl_energy *total, rl_energy *per_rod);

/* Velocity u and angular velocity w at every node of the current state, in
   rod order (rl_sim_nodes xyz triples each, read-only, valid until the next
   call that changes the state). NULL on a callback error. */
const double *rl_sim_velocities(rl_sim *sim);
const double *rl_sim_angular_velocities(rl_sim *sim);

/* Tell the sim that a rod's state or parameters were changed from outside. */
void rl_sim_invalidate(rl_sim *sim);

/* Set by a SIGINT handler; rl_sim_step checks it between steps and clears it. */
extern volatile sig_atomic_t rl_interrupt;

#endif
