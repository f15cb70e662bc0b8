/*
** The interface of an integrator (not a public header): what the sim
** (step/sim.c) asks of the one that steps it, and nothing else. Each
** integrator is one file that keeps its own state and parameters (made from
** rl_sim_params by its create) and steps the rods by the sim's evaluation
** (step/sim_impl.h: rl_sim_eval, rl_sim_check_state, rl_sim_unstable...);
** the sim calls it only through these functions.
**
** Adding an integrator (say IMEX):
**   1. src/step/imex.c: its parameter struct and state, and
**      const rl_integrator_ops rl_imex_ops = {create, destroy, step, ...},
**      every function below filled in (the contracts are those of the
**      rl_sim_* call named beside each);
**   2. its method: RL_IMEX in rl_method (step/sim.h), its name in
**      rl_method_names and its keys in rl_sim_param_set (step/params.c, the
**      one home of parameters), and the one line choosing it in sim.c's
**      `integrators` table;
**   (CMake finds the new file: it globs the folder.)
** Nothing else in sim.c, run.c or the output changes.
*/
#ifndef RL_INTEGRATOR_H
#define RL_INTEGRATOR_H

#include "step/sim.h"

typedef struct rl_integrator_ops {
  /* Its state for sim, its parameters made from sim->p (checked by the
     table already), from the rods as they are; NULL and err on failure. */
  void *(*create)(rl_sim *sim, rl_err *err);
  void (*destroy)(void *self);
  /* rl_sim_step's n steps (the rods are finite, sim->e_min reset when they
     changed from outside). A failed step leaves the last accepted state. */
  int (*step)(void *self, long n, rl_err *err);
  /* rl_sim_show and rl_sim_show_span. */
  int (*show)(void *self, double t, rl_err *err);
  void (*span)(const void *self, double *t0, double *t1);
  /* Its own counters added to st (the sim counts steps and flow evaluations). */
  void (*stats)(const void *self, rl_sim_stats *st);
  /* rl_sim_set_clock: RL_EINVAL if it cannot go on from steps, t. */
  int (*check_clock)(const void *self, long steps, double t, rl_err *err);
  /* The strain below which a rise of the energy is its own noise (M34). */
  double (*noise_strain)(const void *self);
  /* The RL_EUNSTABLE message of rl_sim_unstable: head says what happened,
     mode is the stiffest mode of the state (rl_mode_name; -1 if none could
     be measured) with its rate, dt the step about to be taken. */
  int (*explain)(const void *self, const char *head, int mode, double rate, double dt,
                 rl_err *err);
} rl_integrator_ops;

extern const rl_integrator_ops rl_euler_ops; /* step/euler.c */
extern const rl_integrator_ops rl_bdf_ops;   /* step/bdf.c */

#endif
