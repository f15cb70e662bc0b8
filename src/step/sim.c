/*
** Forward Euler for X and Rodrigues rotation of the frames (model.md "Time
** step", Eq. 3.28-3.30), all rods in one Stokes flow.
*/
#include "step/sim.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kernel/stokes.h"
#include "kernel/stokes_fast.h"

#define RL_PI 3.14159265358979323846

volatile sig_atomic_t rl_interrupt = 0;

struct rl_sim {
  rl_sim_params p;
  rl_rod **rods;
  size_t nrods;
  size_t *offset; /* first node of each rod in the flat arrays */
  size_t nodes;
  double *x, *g, *m, *u, *w; /* 3 * nodes each */
  rl_energy *energy;         /* per rod, of the current state */
  rl_stokes *stokes;
  size_t chunk;              /* nodes per task of the update, on the sums' threads */
  double t;
  long steps;
  int forces_valid, flow_valid;
  double e_first;            /* energy of the first state stepped from */
  int have_e_first;
  char err[512];
};

rl_sim *rl_sim_new(const rl_sim_params *p, rl_rod *const *rods, size_t nrods) {
  if (!(p->mu > 0) || !(p->eps > 0) || !(p->dt > 0) || !isfinite(p->mu) ||
      !isfinite(p->eps) || !isfinite(p->dt) || nrods < 1)
    return NULL;
  for (size_t i = 0; i < nrods; i++) {
    if (!rods[i]) return NULL;
    for (size_t j = 0; j < i; j++)
      if (rods[i] == rods[j]) return NULL;
  }
  rl_sim *sim = calloc(1, sizeof *sim);
  if (!sim) return NULL;
  sim->p = *p;
  sim->nrods = nrods;
  sim->rods = malloc(nrods * sizeof *sim->rods);
  sim->offset = malloc(nrods * sizeof *sim->offset);
  sim->energy = calloc(nrods, sizeof *sim->energy);
  if (!sim->rods || !sim->offset || !sim->energy) goto fail;
  for (size_t i = 0; i < nrods; i++) {
    sim->rods[i] = rods[i];
    sim->offset[i] = sim->nodes;
    sim->nodes += rl_rod_n(rods[i]);
  }
  sim->chunk = sim->nodes / 1024 + 32; /* at most 1024 tasks */
  size_t sz = 3 * sim->nodes * sizeof(double);
  sim->x = malloc(sz);
  sim->g = malloc(sz);
  sim->m = malloc(sz);
  sim->u = malloc(sz);
  sim->w = malloc(sz);
  sim->stokes = rl_stokes_new(sim->nodes);
  if (!sim->x || !sim->g || !sim->m || !sim->u || !sim->w || !sim->stokes)
    goto fail;
  return sim;
fail:
  rl_sim_free(sim);
  return NULL;
}

void rl_sim_free(rl_sim *sim) {
  if (!sim) return;
  free(sim->rods);
  free(sim->offset);
  free(sim->energy);
  free(sim->x);
  free(sim->g);
  free(sim->m);
  free(sim->u);
  free(sim->w);
  rl_stokes_free(sim->stokes);
  free(sim);
}

rl_sim_params rl_sim_params_get(const rl_sim *sim) { return sim->p; }
double rl_sim_time(const rl_sim *sim) { return sim->t; }
long rl_sim_steps(const rl_sim *sim) { return sim->steps; }
size_t rl_sim_nrods(const rl_sim *sim) { return sim->nrods; }
rl_rod *rl_sim_rod(const rl_sim *sim, size_t i) {
  return i < sim->nrods ? sim->rods[i] : NULL;
}
size_t rl_sim_nodes(const rl_sim *sim) { return sim->nodes; }
const char *rl_sim_error(const rl_sim *sim) { return sim->err; }

int rl_sim_set_threads(rl_sim *sim, int nthreads) {
  return rl_stokes_set_threads(sim->stokes, nthreads) ? RL_EINVAL : RL_OK;
}

int rl_sim_threads(const rl_sim *sim) { return rl_stokes_threads(sim->stokes); }

void rl_sim_invalidate(rl_sim *sim) {
  sim->forces_valid = 0;
  sim->flow_valid = 0;
}

static int compute_forces(rl_sim *sim) {
  if (sim->forces_valid) return RL_OK;
  for (size_t i = 0; i < sim->nrods; i++) {
    size_t o = 3 * sim->offset[i];
    int rc = rl_rod_forces(sim->rods[i], sim->t, sim->g + o, sim->m + o,
                           &sim->energy[i]);
    if (rc) {
      snprintf(sim->err, sizeof sim->err,
               "Omega(s,t) of rod %zu failed at step %ld, t = %.9g s", i + 1,
               sim->steps, sim->t);
      return rc;
    }
  }
  sim->forces_valid = 1;
  return RL_OK;
}

static int compute_flow(rl_sim *sim) {
  int rc = compute_forces(sim);
  if (rc || sim->flow_valid) return rc;
  for (size_t i = 0; i < sim->nrods; i++)
    memcpy(sim->x + 3 * sim->offset[i], rl_rod_positions(sim->rods[i]),
           3 * rl_rod_n(sim->rods[i]) * sizeof(double));
  if (rl_stokes_eval(sim->stokes, sim->nodes, sim->x, sim->g, sim->m,
                     sim->p.eps, sim->p.mu, sim->u, sim->w)) {
    snprintf(sim->err, sizeof sim->err, "Stokes sum failed");
    return RL_EINVAL;
  }
  sim->flow_valid = 1;
  return RL_OK;
}

int rl_sim_energy(rl_sim *sim, rl_energy *total, rl_energy *per_rod) {
  int rc = compute_forces(sim);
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

const double *rl_sim_velocities(rl_sim *sim) {
  return compute_flow(sim) ? NULL : sim->u;
}

const double *rl_sim_angular_velocities(rl_sim *sim) {
  return compute_flow(sim) ? NULL : sim->w;
}

/* The likeliest cause of a blow-up, from the two bounds of model.md
   "Stability of forward Euler". */
static void explain_blowup(rl_sim *sim, const char *what) {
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
  int n = snprintf(sim->err, sizeof sim->err,
                   "run went unstable at step %ld (t = %.9g s): %s. ",
                   sim->steps, sim->t, what);
  if (n < 0 || (size_t)n >= sizeof sim->err) return;
  if (worst_tether >= 2)
    snprintf(sim->err + n, sizeof sim->err - n,
             "Likely cause: a tether too stiff for forward Euler, dt*S/(4 pi mu eps) = %.3g > 2; "
             "lower dt or the stiffness, or raise mu",
             worst_tether);
  else
    snprintf(sim->err + n, sizeof sim->err - n,
             "Likely cause: dt too large for the shear/stretch springs, "
             "dt*b/(ds 4 pi mu eps) = %.3g; lower dt",
             worst_spring);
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
    double *x = rl_rod_positions_mut(sim->rods[i]) + 3 * k;
    for (int c = 0; c < 3; c++) x[c] += dt * sim->u[3 * j + c];             /* Eq. 3.28 */
    rl_frame_rotate(rl_rod_frames_mut(sim->rods[i]) + 9 * k, sim->w + 3 * j, dt); /* Eq. 3.30 */
  }
}

int rl_sim_step(rl_sim *sim, long nsteps) {
  sim->err[0] = '\0';
  for (long s = 0; s < nsteps; s++) {
    if (rl_interrupt) {
      rl_interrupt = 0;
      snprintf(sim->err, sizeof sim->err, "interrupted at step %ld (t = %.9g s)",
               sim->steps, sim->t);
      return RL_EINTERRUPT;
    }
    int rc = compute_flow(sim);
    if (rc) return rc;
    rl_energy e;
    rl_sim_energy(sim, &e, NULL);
    if (!sim->have_e_first) {
      sim->e_first = e.total;
      sim->have_e_first = 1;
    }
    if (!isfinite(e.total)) {
      explain_blowup(sim, "the energy is not finite");
      return RL_EUNSTABLE;
    }
    if (e.total > 1e6 * (sim->e_first + 1e-6)) {
      explain_blowup(sim, "the energy grew a million-fold");
      return RL_EUNSTABLE;
    }
    const double dt = sim->p.dt;
    for (size_t i = 0; i < sim->nrods; i++) {
      const double ds = rl_rod_ds(sim->rods[i]);
      const double *u = sim->u + 3 * sim->offset[i];
      for (size_t k = 0; k < rl_rod_n(sim->rods[i]); k++) {
        double v2 = u[3 * k] * u[3 * k] + u[3 * k + 1] * u[3 * k + 1] +
                    u[3 * k + 2] * u[3 * k + 2];
        if (!(v2 * dt * dt <= ds * ds)) {
          char what[128];
          snprintf(what, sizeof what,
                   "node %zu of rod %zu would move more than ds in one step", k + 1,
                   i + 1);
          explain_blowup(sim, what);
          return RL_EUNSTABLE;
        }
      }
    }
    rl_stokes_parallel(sim->stokes, (sim->nodes + sim->chunk - 1) / sim->chunk,
                       update_chunk, sim);
    sim->steps++;
    sim->t = (double)sim->steps * dt;
    rl_sim_invalidate(sim);
  }
  return RL_OK;
}
