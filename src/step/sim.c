/*
** Forward Euler for X and Rodrigues rotation of the frames (docs/model.md
** M19-M20, M33-M34), all rods in one Stokes flow.
*/
#include "step/sim.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kernel/stokes.h"
#include "kernel/stokes_fast.h"
#include "util/pool.h"
#include "util/vec3.h"

struct rl_sim {
  rl_sim_params p;
  rl_rod **rods;
  size_t nrods;
  size_t *offset; /* first node of each rod in the flat arrays */
  size_t nodes;
  double *x, *g, *m, *u, *w; /* 3 * nodes each */
  rl_energy *energy;         /* per rod, of the current state */
  unsigned long *version;    /* each rod's version the forces were computed for */
  double forces_t;           /* and the time */
  int forces_valid, flow_valid;
  double **xs, **ds;         /* each rod's positions and frames, during an update */
  rl_pool *pool;
  rl_stokes *stokes;
  rl_sums sums;
  rl_sums_hook hook;         /* or NULL */
  void *hook_ctx;
  size_t chunk;              /* nodes per task of the update */
  double t;
  long steps;
  rl_sim_stats stats;
  volatile sig_atomic_t *interrupt;
  double e_first;            /* energy of the first state stepped from */
  int have_e_first;
};

rl_sim *rl_sim_new(const rl_sim_params *p, rl_rod *const *rods, size_t nrods, rl_err *err) {
  if (!(p->mu > 0) || !isfinite(p->mu)) {
    rl_err_set(err, RL_EINVAL, "'mu' must be a positive viscosity, got %g", p->mu);
    return NULL;
  }
  if (!(p->eps > 0) || !isfinite(p->eps)) {
    rl_err_set(err, RL_EINVAL, "'eps' must be a positive blob radius, got %g", p->eps);
    return NULL;
  }
  if (!(p->dt > 0) || !isfinite(p->dt)) {
    rl_err_set(err, RL_EINVAL, "'dt' must be a positive time step, got %g", p->dt);
    return NULL;
  }
  if (nrods < 1) {
    rl_err_set(err, RL_EINVAL, "'rods' is empty");
    return NULL;
  }
  size_t nodes = 0;
  for (size_t i = 0; i < nrods; i++) {
    if (!rods[i]) {
      rl_err_set(err, RL_EINVAL, "rods[%zu] is missing", i + 1);
      return NULL;
    }
    for (size_t j = 0; j < i; j++)
      if (rods[i] == rods[j]) {
        rl_err_set(err, RL_EINVAL, "rods[%zu] is rods[%zu] again", i + 1, j + 1);
        return NULL;
      }
    nodes += rl_rod_n(rods[i]);
    if (nodes > SIZE_MAX / (9 * sizeof(double))) {
      rl_err_set(err, RL_EINVAL, "too many nodes in all");
      return NULL;
    }
  }
  rl_sim *sim = calloc(1, sizeof *sim);
  if (!sim) {
    rl_err_set(err, RL_ENOMEM, "no memory for the sim");
    return NULL;
  }
  sim->p = *p;
  sim->nrods = nrods;
  sim->nodes = nodes;
  sim->rods = malloc(nrods * sizeof *sim->rods);
  sim->offset = malloc(nrods * sizeof *sim->offset);
  sim->energy = calloc(nrods, sizeof *sim->energy);
  sim->version = calloc(nrods, sizeof *sim->version);
  sim->xs = malloc(nrods * sizeof *sim->xs);
  sim->ds = malloc(nrods * sizeof *sim->ds);
  size_t sz = 3 * nodes * sizeof(double);
  sim->x = malloc(sz);
  sim->g = malloc(sz);
  sim->m = malloc(sz);
  sim->u = malloc(sz);
  sim->w = malloc(sz);
  sim->pool = rl_pool_new();
  sim->stokes = sim->pool ? rl_stokes_new(nodes, sim->pool) : NULL;
  if (!sim->rods || !sim->offset || !sim->energy || !sim->version || !sim->xs || !sim->ds ||
      !sim->x || !sim->g || !sim->m || !sim->u || !sim->w || !sim->stokes) {
    rl_sim_free(sim);
    rl_err_set(err, RL_ENOMEM, "no memory for a sim of %zu nodes", nodes);
    return NULL;
  }
  for (size_t i = 0, o = 0; i < nrods; i++) {
    sim->rods[i] = rods[i];
    sim->offset[i] = o;
    o += rl_rod_n(rods[i]);
  }
  sim->chunk = nodes / 1024 + 32; /* at most 1024 tasks */
  return sim;
}

void rl_sim_free(rl_sim *sim) {
  if (!sim) return;
  free(sim->rods);
  free(sim->offset);
  free(sim->energy);
  free(sim->version);
  free(sim->xs);
  free(sim->ds);
  free(sim->x);
  free(sim->g);
  free(sim->m);
  free(sim->u);
  free(sim->w);
  rl_stokes_free(sim->stokes);
  rl_pool_free(sim->pool);
  free(sim);
}

rl_sim_params rl_sim_params_get(const rl_sim *sim) { return sim->p; }
double rl_sim_time(const rl_sim *sim) { return sim->t; }
long rl_sim_steps(const rl_sim *sim) { return sim->steps; }
rl_sim_stats rl_sim_stats_get(const rl_sim *sim) { return sim->stats; }
size_t rl_sim_nrods(const rl_sim *sim) { return sim->nrods; }
rl_rod *rl_sim_rod(const rl_sim *sim, size_t i) {
  return i < sim->nrods ? sim->rods[i] : NULL;
}
size_t rl_sim_nodes(const rl_sim *sim) { return sim->nodes; }

int rl_sim_set_threads(rl_sim *sim, int nthreads, rl_err *err) {
  return rl_pool_set_threads(sim->pool, nthreads, err);
}

int rl_sim_threads(const rl_sim *sim) { return rl_pool_threads(sim->pool); }

void rl_sim_set_interrupt(rl_sim *sim, volatile sig_atomic_t *flag) { sim->interrupt = flag; }

void rl_sim_set_sums(rl_sim *sim, rl_sums sums) {
  sim->sums = sums;
  sim->flow_valid = 0;
}

void rl_sim_set_sums_hook(rl_sim *sim, rl_sums_hook fn, void *ctx) {
  sim->hook = fn;
  sim->hook_ctx = ctx;
  sim->flow_valid = 0;
}

/* Whether the forces were computed for the rods as they are, at sim->t. */
static int forces_current(const rl_sim *sim) {
  if (!sim->forces_valid || sim->forces_t != sim->t) return 0;
  for (size_t i = 0; i < sim->nrods; i++)
    if (rl_rod_version(sim->rods[i]) != sim->version[i]) return 0;
  return 1;
}

static int compute_forces(rl_sim *sim, rl_err *err) {
  if (forces_current(sim)) return RL_OK;
  sim->forces_valid = sim->flow_valid = 0;
  for (size_t i = 0; i < sim->nrods; i++) {
    size_t o = 3 * sim->offset[i];
    if (rl_rod_forces(sim->rods[i], sim->t, sim->g + o, sim->m + o, &sim->energy[i], err))
      return rl_err_wrap(err, "Omega(s,t) of rod %zu failed at step %ld (t = %.9g s)", i + 1,
                         sim->steps, sim->t);
    sim->version[i] = rl_rod_version(sim->rods[i]);
  }
  sim->forces_t = sim->t;
  sim->forces_valid = 1;
  return RL_OK;
}

static int compute_flow(rl_sim *sim, rl_err *err) {
  int rc = compute_forces(sim, err);
  if (rc || sim->flow_valid) return rc;
  for (size_t i = 0; i < sim->nrods; i++)
    memcpy(sim->x + 3 * sim->offset[i], rl_rod_positions(sim->rods[i]),
           3 * rl_rod_n(sim->rods[i]) * sizeof(double));
  if (sim->sums == RL_SUMS_REFERENCE)
    rl_stokes_reference(sim->nodes, sim->x, sim->g, sim->m, sim->p.eps, sim->p.mu, sim->u,
                        sim->w);
  else if ((rc = (sim->hook ? sim->hook(sim->hook_ctx, sim->stokes, sim->nodes, sim->x, sim->g,
                                        sim->m, sim->p.eps, sim->p.mu, sim->u, sim->w, err)
                            : rl_stokes_eval(sim->stokes, sim->nodes, sim->x, sim->g, sim->m,
                                             sim->p.eps, sim->p.mu, sim->u, sim->w, err))))
    return rc;
  sim->stats.flow_evaluations++;
  sim->flow_valid = 1;
  return RL_OK;
}

int rl_sim_energy(rl_sim *sim, rl_energy *total, rl_energy *per_rod, rl_err *err) {
  int rc = compute_forces(sim, err);
  if (rc) return rc;
  rl_energy sum = {0, 0, 0, 0, 0, 0};
  for (size_t i = 0; i < sim->nrods; i++) {
    const rl_energy *e = &sim->energy[i];
    sum.bend += e->bend;
    sum.twist += e->twist;
    sum.shear += e->shear;
    sum.stretch += e->stretch;
    sum.tether += e->tether;
    sum.total += e->total;
    if (per_rod) per_rod[i] = *e;
  }
  if (total) *total = sum;
  return RL_OK;
}

const double *rl_sim_velocities(rl_sim *sim, rl_err *err) {
  return compute_flow(sim, err) ? NULL : sim->u;
}

const double *rl_sim_angular_velocities(rl_sim *sim, rl_err *err) {
  return compute_flow(sim, err) ? NULL : sim->w;
}

/* The likeliest cause of a blow-up, from the two bounds of docs/model.md
   M33. Returns RL_EUNSTABLE. */
static int explain_blowup(rl_sim *sim, const char *what, rl_err *err) {
  const rl_sim_params *p = &sim->p;
  double mob = 1.0 / (4 * RL_PI * p->mu * p->eps); /* one blob's mobility */
  double worst_tether = 0, worst_spring = 0;
  for (size_t i = 0; i < sim->nrods; i++) {
    const rl_rod *rod = sim->rods[i];
    for (size_t k = 0; k < rl_rod_ntethers(rod); k++) {
      double v = p->dt * rl_rod_tether(rod, k)->stiffness * mob;
      if (v > worst_tether) worst_tether = v;
    }
    rl_moduli md = rl_rod_moduli(rod);
    for (int c = 0; c < 3; c++) {
      double v = p->dt * md.b[c] / rl_rod_ds(rod) * mob;
      if (v > worst_spring) worst_spring = v;
    }
  }
  if (worst_tether >= 2)
    return rl_err_set(err, RL_EUNSTABLE,
                      "run went unstable at step %ld (t = %.9g s): %s. Likely cause: a tether "
                      "too stiff for forward Euler, dt*S/(4 pi mu eps) = %.3g > 2; lower dt or "
                      "the stiffness, or raise mu",
                      sim->steps, sim->t, what, worst_tether);
  return rl_err_set(err, RL_EUNSTABLE,
                    "run went unstable at step %ld (t = %.9g s): %s. Likely cause: dt too large "
                    "for the shear/stretch springs, dt*b/(ds 4 pi mu eps) = %.3g; lower dt",
                    sim->steps, sim->t, what, worst_spring);
}

/* Forward Euler and Rodrigues for the nodes of one chunk (flat numbering). */
static void update_chunk(void *ctx, size_t task) {
  rl_sim *sim = ctx;
  const double dt = sim->p.dt;
  size_t a = task * sim->chunk, b = a + sim->chunk < sim->nodes ? a + sim->chunk : sim->nodes;
  size_t i = 0;
  for (size_t j = a; j < b; j++) {
    while (i + 1 < sim->nrods && sim->offset[i + 1] <= j) i++;
    size_t k = j - sim->offset[i];
    double *x = sim->xs[i] + 3 * k;
    for (int c = 0; c < 3; c++) x[c] += dt * sim->u[3 * j + c]; /* M19 */
    rl_frame_rotate(sim->ds[i] + 9 * k, sim->w + 3 * j, dt);     /* M20 */
  }
}

int rl_sim_step(rl_sim *sim, long nsteps, rl_err *err) {
  for (long s = 0; s < nsteps; s++) {
    if (sim->interrupt && *sim->interrupt) {
      *sim->interrupt = 0;
      return rl_err_set(err, RL_EINTERRUPT, "interrupted at step %ld (t = %.9g s)",
                        sim->steps, sim->t);
    }
    int rc = compute_flow(sim, err);
    if (rc) return rc;
    rl_energy e;
    rl_sim_energy(sim, &e, NULL, NULL);
    if (!sim->have_e_first) {
      sim->e_first = e.total;
      sim->have_e_first = 1;
    }
    if (!isfinite(e.total)) return explain_blowup(sim, "the energy is not finite", err);
    if (e.total > 1e6 * (sim->e_first + 1e-6))
      return explain_blowup(sim, "the energy grew a million-fold", err);
    const double dt = sim->p.dt;
    for (size_t i = 0; i < sim->nrods; i++) {
      const double ds = rl_rod_ds(sim->rods[i]);
      const double *u = sim->u + 3 * sim->offset[i];
      for (size_t k = 0; k < rl_rod_n(sim->rods[i]); k++) {
        if (!(rl_dot3(u + 3 * k, u + 3 * k) * dt * dt <= ds * ds)) {
          char what[128];
          snprintf(what, sizeof what,
                   "node %zu of rod %zu would move more than ds in one step", k + 1, i + 1);
          return explain_blowup(sim, what, err);
        }
      }
    }
    for (size_t i = 0; i < sim->nrods; i++) {
      sim->xs[i] = rl_rod_positions_mut(sim->rods[i]);
      sim->ds[i] = rl_rod_frames_mut(sim->rods[i]);
    }
    rc = rl_pool_run(sim->pool, (sim->nodes + sim->chunk - 1) / sim->chunk, update_chunk, sim,
                     err);
    if (rc) return rc;
    sim->steps++;
    sim->stats.steps++;
    sim->t = (double)sim->steps * dt;
  }
  return RL_OK;
}
