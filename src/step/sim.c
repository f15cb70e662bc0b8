/*
** Rods in one Stokes flow: the evaluation every integrator calls (forces,
** Stokes sums: docs/model.md M16-M18), energy, the blow-up checks and their
** diagnosis (M33-M35). The integrators are in step/euler.c and step/bdf.c.
*/
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kernel/dense.h"
#include "kernel/mobility.h"
#include "kernel/stokes.h"
#include "step/params.h"
#include "step/clamp.h"
#include "step/contact.h"
#include "step/sim_impl.h"
#include "util/vec3.h"

const char *rl_method_name(rl_method m) { return rl_method_names[m == RL_BDF]; }

/* Every position and frame entry of the rod finite: where it is not, says which. */
static int rod_finite(const rl_rod *rod, size_t i, rl_err *err) {
  const double *x = rl_rod_positions(rod), *d = rl_rod_frames(rod);
  for (size_t k = 0; k < rl_rod_n(rod); k++) {
    for (int c = 0; c < 3; c++)
      if (!isfinite(x[3 * k + c]))
        return rl_err_set(err, RL_EINVAL, "rods[%zu]: node %zu has a non-finite position "
                          "(%g, %g, %g)", i + 1, k + 1, x[3 * k], x[3 * k + 1], x[3 * k + 2]);
    for (int c = 0; c < 9; c++)
      if (!isfinite(d[9 * k + c]))
        return rl_err_set(err, RL_EINVAL, "rods[%zu]: node %zu has a non-finite frame", i + 1,
                          k + 1);
  }
  return RL_OK;
}

/* The sim's parameters by their table (step/params.h), bdf's zeros made its
   defaults, contact by its own. */
static int check_params(rl_sim_params *p, rl_err *err) {
  if (p->method != RL_EULER && p->method != RL_BDF)
    return rl_err_set(err, RL_EINVAL, "unknown method %d", (int)p->method);
  rl_param_fill_zeros(&rl_sim_param_set, p, (int)p->method);
  int rc = rl_param_check(&rl_sim_param_set, p, (int)p->method, err);
  if (rc == RL_OK && (rc = rl_param_check(&rl_contact_param_set, &p->contact, 0, err)))
    rl_err_wrap(err, "contact");
  return rc;
}

rl_sim *rl_sim_new(const rl_sim_params *params, rl_rod *const *rods, size_t nrods,
                   rl_err *err) {
  rl_sim_params p = *params;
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
    if (rod_finite(rods[i], i, err)) return NULL;
    nodes += rl_rod_n(rods[i]);
    if (nodes > SIZE_MAX / (9 * sizeof(double))) {
      rl_err_set(err, RL_EINVAL, "too many nodes in all");
      return NULL;
    }
  }
  if (check_params(&p, err)) return NULL;
  rl_sim *sim = calloc(1, sizeof *sim);
  if (!sim) {
    rl_err_set(err, RL_ENOMEM, "no memory for the sim");
    return NULL;
  }
  sim->p = p;
  sim->nrods = nrods;
  sim->nodes = nodes;
  sim->rods = malloc(nrods * sizeof *sim->rods);
  sim->offset = malloc(nrods * sizeof *sim->offset);
  sim->energy = calloc(nrods, sizeof *sim->energy);
  sim->version = calloc(nrods, sizeof *sim->version);
  sim->stepped = calloc(nrods, sizeof *sim->stepped);
  sim->xs = malloc(nrods * sizeof *sim->xs);
  sim->ds = malloc(nrods * sizeof *sim->ds);
  size_t sz = 3 * nodes * sizeof(double);
  sim->x = malloc(sz);
  sim->g = malloc(sz);
  sim->m = malloc(sz);
  sim->u = malloc(sz);
  sim->w = malloc(sz);
  sim->u_prev = malloc(sz);
  sim->w_prev = malloc(sz);
  sim->loads = calloc(nrods, sizeof *sim->loads);
  sim->loads_version = calloc(nrods, sizeof *sim->loads_version);
  sim->pool = rl_pool_new();
  sim->stokes = sim->pool ? rl_stokes_new(nodes, sim->pool) : NULL;
  if (!sim->rods || !sim->offset || !sim->energy || !sim->version || !sim->stepped ||
      !sim->xs || !sim->ds || !sim->x || !sim->g || !sim->m || !sim->u || !sim->w ||
      !sim->u_prev || !sim->w_prev || !sim->loads || !sim->loads_version || !sim->stokes) {
    rl_sim_free(sim);
    rl_err_set(err, RL_ENOMEM, "no memory for a sim of %zu nodes", nodes);
    return NULL;
  }
  for (size_t i = 0, o = 0; i < nrods; i++) {
    sim->rods[i] = rods[i];
    sim->offset[i] = o;
    o += rl_rod_n(rods[i]);
    sim->stepped[i] = rl_rod_version(rods[i]) - 1; /* not stepped yet */
  }
  sim->chunk = nodes / 1024 + 32; /* at most 1024 tasks */
  sim->t_stop = NAN;
  if (p.method == RL_BDF && !(sim->bdf = rl_bdf_new(sim, err))) {
    rl_sim_free(sim);
    return NULL;
  }
  return sim;
}

void rl_sim_free(rl_sim *sim) {
  if (!sim) return;
  rl_bdf_free(sim->bdf);
  free(sim->rods);
  free(sim->offset);
  free(sim->energy);
  free(sim->version);
  free(sim->stepped);
  free(sim->xs);
  free(sim->ds);
  free(sim->loads);
  free(sim->loads_version);
  free(sim->ext);
  free(sim->clamps);
  free(sim->reactions);
  free(sim->x);
  free(sim->g);
  free(sim->m);
  free(sim->u);
  free(sim->w);
  free(sim->parts);
  free(sim->u_prev);
  free(sim->w_prev);
  rl_stokes_free(sim->stokes);
  rl_pool_free(sim->pool);
  free(sim);
}

rl_sim_params rl_sim_params_get(const rl_sim *sim) { return sim->p; }
double rl_sim_time(const rl_sim *sim) { return sim->t; }
long rl_sim_steps(const rl_sim *sim) { return sim->steps; }

rl_sim_stats rl_sim_stats_get(const rl_sim *sim) {
  rl_sim_stats st = sim->stats;
  if (sim->bdf) rl_bdf_stats(sim, &st);
  return st;
}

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

int rl_sim_check_interrupt(rl_sim *sim, rl_err *err) {
  if (!sim->interrupt || !*sim->interrupt) return RL_OK;
  const int sig = *sim->interrupt;
  *sim->interrupt = 0;
  return rl_err_set(err, RL_EINTERRUPT, "interrupted%s at step %ld (t = %.9g s)",
                    sig == SIGTERM ? " by SIGTERM" : sig == SIGHUP ? " by SIGHUP" : "",
                    sim->steps, sim->t);
}

void rl_sim_set_sums(rl_sim *sim, rl_sums sums) {
  sim->sums = sums;
  sim->flow_valid = sim->parts_valid = 0;
}

void rl_sim_set_sums_hook(rl_sim *sim, rl_sums_hook fn, void *ctx) {
  sim->hook = fn;
  sim->hook_ctx = ctx;
  sim->flow_valid = sim->parts_valid = 0;
}

void rl_sim_set_stop_time(rl_sim *sim, double t) { sim->t_stop = t; }

void rl_sim_set_energy_root(rl_sim *sim, int on, double e) {
  sim->root_on = on;
  sim->e_root = e;
}

int rl_sim_at_root(const rl_sim *sim) { return sim->at_root; }

int rl_sim_changed_outside(const rl_sim *sim) {
  for (size_t i = 0; i < sim->nrods; i++)
    if (rl_rod_version(sim->rods[i]) != sim->stepped[i]) return 1;
  return 0;
}

void rl_sim_mark_stepped(rl_sim *sim) {
  for (size_t i = 0; i < sim->nrods; i++) sim->stepped[i] = rl_rod_version(sim->rods[i]);
}

/* Whether the forces were computed for the rods as they are, at time t. */
static int forces_current(const rl_sim *sim, double t) {
  if (!sim->forces_valid || sim->forces_t != t) return 0;
  for (size_t i = 0; i < sim->nrods; i++)
    if (rl_rod_version(sim->rods[i]) != sim->version[i] ||
        (sim->loads[i] && rl_loads_version(sim->loads[i]) != sim->loads_version[i]))
      return 0;
  return 1;
}

/* The clamps of every rod in the flat numbering, after a change of the loads. */
static int gather_clamps(rl_sim *sim, rl_err *err) {
  size_t k = rl_sim_nclamps(sim);
  if (k != sim->nclamps) {
    rl_clamp_ref *c = realloc(sim->clamps, (k ? k : 1) * sizeof *c);
    if (c) sim->clamps = c;
    rl_reaction *r = c ? realloc(sim->reactions, (k ? k : 1) * sizeof *r) : NULL;
    if (r) sim->reactions = r;
    if (!c || !r) return rl_err_set(err, RL_ENOMEM, "no memory for %zu clamps", k);
    sim->nclamps = k;
  }
  k = 0;
  for (size_t i = 0; i < sim->nrods; i++)
    for (size_t j = 0; sim->loads[i] && j < rl_loads_nclamps(sim->loads[i]); j++, k++) {
      const rl_clamp *c = rl_loads_clamp_get(sim->loads[i], j);
      sim->clamps[k] = (rl_clamp_ref){i, sim->offset[i] + c->node, c};
    }
  return RL_OK;
}

/* The external loads of each rod at time t (M39) and the contact forces
   (M42), added to the rods' own g and m. */
static int add_outside_loads(rl_sim *sim, double t, rl_err *err) {
  int rc = gather_clamps(sim, err);
  for (size_t i = 0; rc == RL_OK && i < sim->nrods; i++) {
    if (!sim->loads[i]) continue;
    size_t o = sim->offset[i];
    if (rl_loads_apply(sim->loads[i], t, sim->g + 3 * o, sim->m + 3 * o, sim->ext + 6 * o, err))
      return rl_err_wrap(err, "a load on rod %zu failed at step %ld (t = %.9g s)", i + 1,
                         sim->steps, t);
    sim->loads_version[i] = rl_loads_version(sim->loads[i]);
  }
  sim->work.contact_energy =
      sim->p.contact.distance > 0
          ? rl_contact_add(&sim->p.contact, sim->rods, sim->nrods, sim->offset, sim->g)
          : 0;
  return rc;
}

/* The powers of the current state (M43): the external loads', the clamps'
   and the dissipation, sum of g.u + m.w over all nodes, reactions included. */
static void compute_powers(rl_sim *sim) {
  rl_sim_work *p = &sim->work;
  p->load_power = p->motor_power = p->force_power = p->torque_power = 0;
  for (size_t i = 0; sim->ext && i < sim->nodes; i++)
    p->load_power += rl_dot3(sim->ext + 6 * i, sim->u + 3 * i) +
                     rl_dot3(sim->ext + 6 * i + 3, sim->w + 3 * i);
  for (size_t i = 0; i < 3 * sim->nodes; i++) { /* M49 */
    p->force_power += sim->g[i] * sim->u[i];
    p->torque_power += sim->m[i] * sim->w[i];
  }
  for (size_t q = 0; q < sim->nclamps; q++) {
    const rl_reaction *r = &sim->reactions[q];
    size_t j = sim->clamps[q].flat;
    p->motor_power += r->power;
    p->force_power += rl_dot3(r->force, sim->u + 3 * j);
    p->torque_power += rl_dot3(r->torque, sim->w + 3 * j);
  }
  p->dissipation = p->force_power + p->torque_power;
}

static int compute_forces(rl_sim *sim, double t, rl_err *err) {
  if (forces_current(sim, t)) return RL_OK;
  sim->forces_valid = sim->flow_valid = sim->parts_valid = 0;
  for (size_t i = 0; i < sim->nrods; i++) {
    size_t o = 3 * sim->offset[i];
    if (rl_rod_forces_torque(sim->rods[i], t, sim->p.torque, sim->g + o, sim->m + o,
                             &sim->energy[i], err))
      return rl_err_wrap(err, "Omega(s,t) of rod %zu failed at step %ld (t = %.9g s)", i + 1,
                         sim->steps, t);
    sim->version[i] = rl_rod_version(sim->rods[i]);
  }
  int rc = add_outside_loads(sim, t, err);
  if (rc) return rc;
  sim->forces_t = t;
  sim->forces_valid = 1;
  return RL_OK;
}

/* u and w at the nodes sim->x from the loads g, m, with the sim's sums. */
static int stokes_sums(rl_sim *sim, const double *g, const double *m, double *u, double *w,
                       rl_err *err) {
  if (sim->sums == RL_SUMS_REFERENCE) {
    rl_stokes_reference(sim->nodes, sim->x, g, m, sim->p.eps, sim->p.mu, u, w);
    return RL_OK;
  }
  if (sim->hook)
    return sim->hook(sim->hook_ctx, sim->stokes, sim->nodes, sim->x, g, m, sim->p.eps, sim->p.mu,
                     u, w, err);
  return rl_stokes_eval(sim->stokes, sim->nodes, sim->x, g, m, sim->p.eps, sim->p.mu, u, w,
                        err);
}

static int compute_flow(rl_sim *sim, double t, rl_err *err) {
  int rc = compute_forces(sim, t, err);
  if (rc || sim->flow_valid) return rc;
  for (size_t i = 0; i < sim->nrods; i++)
    memcpy(sim->x + 3 * sim->offset[i], rl_rod_positions(sim->rods[i]),
           3 * rl_rod_n(sim->rods[i]) * sizeof(double));
  if ((rc = stokes_sums(sim, sim->g, sim->m, sim->u, sim->w, err))) return rc;
  if (sim->nclamps &&
      (rc = rl_clamps_solve(sim->nclamps, sim->clamps, sim->nodes, sim->x, sim->p.eps, sim->p.mu,
                            t, sim->u, sim->w, sim->reactions, err)))
    return rl_err_wrap(err, "the clamps failed at step %ld (t = %.9g s)", sim->steps, t);
  compute_powers(sim);
  sim->stats.flow_evaluations++;
  sim->flow_valid = 1;
  return RL_OK;
}

int rl_sim_eval(rl_sim *sim, double t, rl_err *err) { return compute_flow(sim, t, err); }
int rl_sim_eval_forces(rl_sim *sim, double t, rl_err *err) {
  return compute_forces(sim, t, err);
}

int rl_sim_energy(rl_sim *sim, rl_energy *total, rl_energy *per_rod, rl_err *err) {
  int rc = compute_forces(sim, sim->t, err);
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
  return compute_flow(sim, sim->t, err) ? NULL : sim->u;
}

const double *rl_sim_angular_velocities(rl_sim *sim, rl_err *err) {
  return compute_flow(sim, sim->t, err) ? NULL : sim->w;
}

/* ---------- what drives the flow (docs/PHYSICS.md) ---------- */

void rl_sim_set_units(rl_sim *sim, rl_units units) { sim->p.units = units; }
rl_units rl_sim_units(const rl_sim *sim) { return sim->p.units; }

void rl_sim_set_torque(rl_sim *sim, rl_torque torque) {
  sim->p.torque = torque;
  sim->forces_valid = sim->flow_valid = sim->parts_valid = 0;
}

rl_torque rl_sim_torque(const rl_sim *sim) { return sim->p.torque; }

const double *rl_sim_forces(rl_sim *sim, rl_err *err) {
  return compute_forces(sim, sim->t, err) ? NULL : sim->g;
}

const double *rl_sim_torques(rl_sim *sim, rl_err *err) {
  return compute_forces(sim, sim->t, err) ? NULL : sim->m;
}

/* The flow is linear in (g, m): two more sums give the part of each. */
int rl_sim_velocity_parts(rl_sim *sim, rl_sim_parts *out, rl_err *err) {
  int rc = compute_flow(sim, sim->t, err);
  if (rc) return rc;
  const size_t v = 3 * sim->nodes;
  if (!sim->parts && !(sim->parts = calloc(5 * v, sizeof *sim->parts)))
    return rl_err_set(err, RL_ENOMEM, "no memory for the velocity parts of %zu nodes",
                      sim->nodes);
  double *uf = sim->parts, *wf = uf + v, *ut = wf + v, *wt = ut + v, *zero = wt + v;
  if (!sim->parts_valid) {
    if ((rc = stokes_sums(sim, sim->g, zero, uf, wf, err)) ||
        (rc = stokes_sums(sim, zero, sim->m, ut, wt, err)))
      return rc;
    sim->stats.flow_evaluations += 2;
    sim->parts_valid = 1;
  }
  out->u_force = uf, out->w_force = wf, out->u_torque = ut, out->w_torque = wt;
  return RL_OK;
}

/* M49: the power the rods (and the clamps' reactions) put into the fluid,
   sum g.u + m.w, of the current state (compute_powers). */
int rl_sim_power(rl_sim *sim, double *power, double *force_part, double *torque_part,
                 rl_err *err) {
  int rc = compute_flow(sim, sim->t, err);
  if (rc) return rc;
  if (power) *power = sim->work.dissipation;
  if (force_part) *force_part = sim->work.force_power;
  if (torque_part) *torque_part = sim->work.torque_power;
  return RL_OK;
}

int rl_sim_set_clock(rl_sim *sim, long steps, double t, rl_err *err) {
  if (steps < 0) return rl_err_set(err, RL_EINVAL, "the step count must be >= 0, got %ld", steps);
  if (!(t >= 0) || !isfinite(t)) return rl_err_set(err, RL_EINVAL, "the time must be >= 0, got %g", t);
  if (sim->p.method == RL_EULER && t != (double)steps * sim->p.dt)
    return rl_err_set(err, RL_EINVAL, "t = %.17g is not %ld steps of dt = %g", t, steps,
                      sim->p.dt);
  sim->steps = steps;
  sim->t = t;
  sim->forces_valid = sim->flow_valid = 0;
  return RL_OK;
}

int rl_sim_flow_at(rl_sim *sim, size_t npoints, const double *points, double *u, double *w,
                   rl_err *err) {
  int rc = compute_flow(sim, sim->t, err); /* also brings sim->x up to date */
  if (rc) return rc;
  for (size_t i = 0; i < npoints; i++) {
    double wi[3], *wp = w ? w + 3 * i : wi;
    rl_stokes_at(points + 3 * i, sim->nodes, sim->x, sim->g, sim->m, sim->p.eps, sim->p.mu,
                 u + 3 * i, wp);
    /* the clamps' reactions load the fluid too (M40) */
    for (size_t q = 0; q < sim->nclamps; q++) {
      const rl_reaction *r = &sim->reactions[q];
      double uq[3], wq[3];
      rl_stokes_at(points + 3 * i, 1, sim->x + 3 * sim->clamps[q].flat, r->force, r->torque,
                   sim->p.eps, sim->p.mu, uq, wq);
      for (int c = 0; c < 3; c++) u[3 * i + c] += uq[c], wp[c] += wq[c];
    }
  }
  return RL_OK;
}

/* One warning of rl_sim_regime, formatted. */
static int warn(rl_warn_fn fn, void *ctx, const char *fmt, ...) RL_PRINTF(3, 4);
static int warn(rl_warn_fn fn, void *ctx, const char *fmt, ...) {
  char msg[600];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  if (fn) fn(ctx, msg);
  return 1;
}

int rl_sim_regime(const rl_sim *sim, rl_warn_fn fn, void *ctx) {
  const rl_sim_params *p = &sim->p;
  int count = 0;
  double water = rl_units_water(sim->p.units);
  if (p->mu < RL_REGIME_MU_LOW * water || p->mu > RL_REGIME_MU_HIGH * water)
    count += warn(fn, ctx, "mu = %g is %.3g times water's viscosity (%g %s) in the sim's units "
                  "'%s': a number meant for other units? (docs/PHYSICS.md, \"Units\")", p->mu,
                  p->mu / water, water, rl_units_label(sim->p.units, RL_Q_VISCOSITY),
                  rl_units_name(sim->p.units));
  for (size_t i = 0; i < sim->nrods; i++) {
    const rl_rod *rod = sim->rods[i];
    double ratio = p->eps / rl_rod_ds(rod);
    rl_moduli md = rl_rod_moduli(rod);
    if (sim->p.units != RL_UNITS_THESIS && md.a[0] == 3.5e-3 && md.b[0] == 0.8)
      count += warn(fn, ctx, "rod %zu has the default moduli of thesis Table 4.2, which are in "
                    "the thesis' units (a = 3.5e-3 dag um^3 s^-2 = 35 pN um^2), but the sim's "
                    "units are '%s': set them with rod:moduli (docs/PHYSICS.md, \"Units\")",
                    i + 1, rl_units_name(sim->p.units));
    if (ratio > RL_REGIME_EPS_DS_HIGH)
      count += warn(fn, ctx, "rod %zu: eps/ds = %.3g > %g: the mobility has nearly immobile "
                    "modes shorter than eps (condition number above %.0e), so the late "
                    "relaxation does not converge as ds shrinks; keep eps/ds in %g..%g "
                    "(docs/PHYSICS.md, \"Resolution in ds\", docs/figures/physics_condition.png)",
                    i + 1, ratio, RL_REGIME_EPS_DS_HIGH, RL_REGIME_COND_AT_HIGH,
                    RL_REGIME_EPS_DS_LOW, RL_REGIME_EPS_DS_HIGH);
    else if (ratio < RL_REGIME_EPS_DS_LOW)
      count += warn(fn, ctx, "rod %zu: eps/ds = %.3g < %g: the blobs do not overlap, the rod "
                    "is a string of beads, and forward Euler needs dt ~ eps^3/ds, a bound the "
                    "blow-up check does not name; keep eps/ds in %g..%g (docs/PHYSICS.md, "
                    "\"Warnings\", docs/figures/physics_condition.png)",
                    i + 1, ratio, RL_REGIME_EPS_DS_LOW, RL_REGIME_EPS_DS_LOW,
                    RL_REGIME_EPS_DS_HIGH);
    const rl_wave *w = rl_rod_wave(rod);
    if (!w || w->sigma == 0 || w->tau == 0) continue;
    double kap = fmax(fabs(w->kappa1), fabs(w->kappa2)), tau = fabs(w->tau);
    double radius = kap / (kap * kap + tau * tau); /* M26 */
    if (p->eps > RL_REGIME_EPS_RADIUS * radius * (1 + 1e-9)) /* Sim 1 sits at r/2: not warned */
      count += warn(fn, ctx, "rod %zu: eps = %g is %.2g times the radius %.3g of the helix its "
                    "wave Omega drives (M26): above %g times it the swimming speed is set by "
                    "the blob size, peaking near eps = radius, and driven by the torques' "
                    "rotlets (docs/PHYSICS.md, \"Swimming speed and eps\", "
                    "docs/figures/physics_swim_eps.png)",
                    i + 1, p->eps, p->eps / radius, radius, RL_REGIME_EPS_RADIUS);
  }
  return count;
}

int rl_sim_mobility_condition(rl_sim *sim, double *cond, double *lmin, double *lmax,
                              rl_err *err) {
  if (sim->nodes > RL_SIM_MOBILITY_NMAX)
    return rl_err_set(err, RL_EINVAL, "the mobility of %zu nodes is too large to decompose "
                      "(at most %d nodes)", sim->nodes, RL_SIM_MOBILITY_NMAX);
  int rc = compute_flow(sim, sim->t, err);
  if (rc) return rc;
  const size_t N = 6 * sim->nodes;
  double *K = malloc(N * N * sizeof *K), lo, hi;
  if (!K) return rl_err_set(err, RL_ENOMEM, "no memory for the mobility of %zu nodes", sim->nodes);
  rl_mobility_matrix(sim->nodes, sim->x, sim->p.eps, K);
  rc = rl_dense_sym_extremes(N, K, &lo, &hi, err);
  free(K);
  if (rc) return rc;
  /* the entries' own rounding moves eigenvalues by ~1e-16 hi: below 1e-15 hi
     the smallest one is not resolved */
  if (cond) *cond = lo > 1e-15 * hi ? hi / lo : INFINITY;
  if (lmin) *lmin = lo;
  if (lmax) *lmax = hi;
  return RL_OK;
}

/* ---------- blow-up: detection (M34) and diagnosis (M33, M35) ---------- */

static const char *const mode_names[5] = {"bending", "twist", "shear", "stretch", "tether"};

/* The a priori bounds of M33 and M35 for a step dt, largest first: which
   spring of the model is stiffest for forward Euler. */
static int a_priori(const rl_sim *sim, double dt, double *value) {
  const rl_sim_params *p = &sim->p;
  double mob = rl_stokes_self_mobility(p->mu, p->eps);             /* M18 */
  double rmob = rl_stokes_self_rotational_mobility(p->mu, p->eps); /* M18 */
  double v[5] = {0, 0, 0, 0, 0};
  for (size_t i = 0; i < sim->nrods; i++) {
    const rl_rod *rod = sim->rods[i];
    rl_moduli md = rl_rod_moduli(rod);
    double ds = rl_rod_ds(rod);
    v[0] = fmax(v[0], dt * fmax(md.a[0], md.a[1]) / ds * rmob); /* M35 */
    v[1] = fmax(v[1], dt * md.a[2] / ds * rmob);                /* M35 */
    v[2] = fmax(v[2], dt * fmax(md.b[0], md.b[1]) / ds * mob);  /* M33 */
    v[3] = fmax(v[3], dt * md.b[2] / ds * mob);                 /* M33 */
    for (size_t k = 0; k < rl_rod_ntethers(rod); k++)
      v[4] = fmax(v[4], dt * rl_rod_tether(rod, k)->stiffness * mob); /* M33 */
  }
  int best = 0;
  for (int c = 1; c < 5; c++)
    if (v[c] > v[best]) best = c;
  *value = v[best];
  return best;
}

/* The state (positions, frames) of every rod, saved or put back. */
typedef struct saved_state {
  double *x, *d;
} saved_state;

static int save_state(rl_sim *sim, saved_state *s) {
  s->x = malloc(3 * sim->nodes * sizeof(double));
  s->d = malloc(9 * sim->nodes * sizeof(double));
  if (!s->x || !s->d) {
    free(s->x);
    free(s->d);
    return -1;
  }
  for (size_t i = 0; i < sim->nrods; i++) {
    size_t o = sim->offset[i], n = rl_rod_n(sim->rods[i]);
    memcpy(s->x + 3 * o, rl_rod_positions(sim->rods[i]), 3 * n * sizeof(double));
    memcpy(s->d + 9 * o, rl_rod_frames(sim->rods[i]), 9 * n * sizeof(double));
  }
  return 0;
}

/* The saved state moved by h (vu, vw): positions by h vu, frames turned by h vw. */
static void put_state(rl_sim *sim, const saved_state *s, double h, const double *vu,
                      const double *vw) {
  for (size_t i = 0; i < sim->nrods; i++) {
    size_t o = sim->offset[i], n = rl_rod_n(sim->rods[i]);
    double *x = rl_rod_positions_mut(sim->rods[i]), *d = rl_rod_frames_mut(sim->rods[i]);
    memcpy(x, s->x + 3 * o, 3 * n * sizeof(double));
    memcpy(d, s->d + 9 * o, 9 * n * sizeof(double));
    if (h == 0) continue;
    for (size_t k = 0; k < n; k++) {
      for (int c = 0; c < 3; c++) x[3 * k + c] += h * vu[3 * (o + k) + c];
      rl_frame_rotate(d + 9 * k, vw + 3 * (o + k), h);
    }
  }
}

/* max over nodes of |vu|/ds and |vw|: the size of a motion, in segments and radians. */
static double motion_size(const rl_sim *sim, const double *vu, const double *vw) {
  double s = 0;
  for (size_t i = 0; i < sim->nrods; i++) {
    double ds = rl_rod_ds(sim->rods[i]);
    for (size_t k = sim->offset[i]; k < sim->offset[i] + rl_rod_n(sim->rods[i]); k++)
      s = fmax(s, fmax(sqrt(rl_dot3(vu + 3 * k, vu + 3 * k)) / ds,
                       sqrt(rl_dot3(vw + 3 * k, vw + 3 * k))));
  }
  return s;
}

/*
** The stiffest mode of the current state (M35): power iteration on the
** Jacobian of (u, w), each product a difference quotient of the flow along
** the mode (a dozen Stokes sums), from the state's own velocities; then the
** energy components' second differences along the mode say which spring it
** strains. Returns the mode's component (0..4) and its rate, or -1.
*/
static int stiffest_mode(rl_sim *sim, double *rate) {
  const size_t n3 = 3 * sim->nodes;
  saved_state s;
  double *v = malloc(4 * n3 * sizeof(double));
  if (!v || save_state(sim, &s)) {
    free(v);
    return -1;
  }
  double *vu = v, *vw = v + n3, *f0 = v + 2 * n3, *f0w = v + 3 * n3;
  int best = -1;
  if (compute_flow(sim, sim->t, NULL)) goto done;
  memcpy(f0, sim->u, n3 * sizeof(double));
  memcpy(f0w, sim->w, n3 * sizeof(double));
  memcpy(vu, f0, n3 * sizeof(double));
  memcpy(vw, f0w, n3 * sizeof(double));
  if (!(motion_size(sim, vu, vw) > 0))
    for (size_t j = 0; j < n3; j++) vu[j] = (j / 3) % 2 ? 1 : -1; /* a rod at rest */
  double lambda = 0;
  for (int it = 0; it < 12; it++) {
    double size = motion_size(sim, vu, vw);
    if (!(size > 0) || !isfinite(size)) goto done;
    double h = 1e-7 / size;
    put_state(sim, &s, h, vu, vw);
    if (compute_flow(sim, sim->t, NULL)) goto done;
    for (size_t j = 0; j < n3; j++) {
      vu[j] = (sim->u[j] - f0[j]) / h;
      vw[j] = (sim->w[j] - f0w[j]) / h;
    }
    lambda = motion_size(sim, vu, vw) / size; /* |J v| / |v| */
  }
  /* the energy split of the mode: E_c(y + a v) + E_c(y - a v) - 2 E_c(y) */
  double a = 1e-4 / motion_size(sim, vu, vw), share[5] = {0, 0, 0, 0, 0};
  for (int sgn = -1; sgn <= 1; sgn++) {
    rl_energy e;
    put_state(sim, &s, sgn * a, vu, vw);
    if (rl_sim_energy(sim, &e, NULL, NULL)) goto done;
    double comp[5] = {e.bend, e.twist, e.shear, e.stretch, e.tether};
    for (int c = 0; c < 5; c++) share[c] += (sgn == 0 ? -2 : 1) * comp[c];
  }
  best = 0;
  for (int c = 1; c < 5; c++)
    if (fabs(share[c]) > fabs(share[best])) best = c;
  *rate = lambda;
done:
  put_state(sim, &s, 0, NULL, NULL);
  free(s.x);
  free(s.d);
  free(v);
  return best;
}

int rl_sim_unstable(rl_sim *sim, double dt, const char *what, rl_err *err) {
  char head[512];
  snprintf(head, sizeof head, "run went unstable at step %ld (t = %.9g s): %s", sim->steps,
           sim->t, what);
  double rate = 0;
  int mode = stiffest_mode(sim, &rate);
  if (sim->p.method == RL_BDF) {
    if (mode < 0)
      return rl_err_set(err, RL_EUNSTABLE, "%s; tighten 'rtol', bound the step ('dt_max') or "
                        "lower 'max_order' (2 is A-stable)", head);
    return rl_err_set(err, RL_EUNSTABLE, "%s. The stiffest mode of this state is %s (rate "
                      "%.3g 1/s); tighten 'rtol', bound the step ('dt_max' below %.3g s) or lower "
                      "'max_order' (2 is A-stable)",
                      head, mode_names[mode], rate, 1 / rate);
  }
  const char *advice[5] = {"lower dt or a1, a2, or raise mu", "lower dt or a3, or raise mu",
                           "lower dt or b1, b2, or raise mu", "lower dt or b3, or raise mu",
                           "lower dt or the tether stiffness, or raise mu"};
  if (mode < 0) { /* no finite state to measure: the a priori bounds */
    double v;
    mode = a_priori(sim, dt, &v);
    return rl_err_set(err, RL_EUNSTABLE, "%s. Likely cause, from the bounds of docs/model.md "
                      "M33/M35: the %s springs, dt*k/(4 pi mu eps) = %.3g (forward Euler "
                      "needs about < 2); %s, or use method = \"bdf\"", head, mode_names[mode],
                      v, advice[mode]);
  }
  return rl_err_set(err, RL_EUNSTABLE, "%s. The stiffest mode of this state is %s, rate "
                    "%.3g 1/s: dt*rate = %.3g, and forward Euler needs < 2 (dt < %.3g s); "
                    "%s, or use method = \"bdf\"", head, mode_names[mode], rate, dt * rate,
                    2 / rate, advice[mode]);
}

/*
** The energy floor below which a rise is noise: strains of 1e-6 (round-off),
** or with bdf of a few rtol, the error it allows in a position over ds (a
** relaxed rod's energy wanders at that level: measured up to 2 rtol with the
** Table 4.3 rod after its relaxation). Stretch strains cost b3, bending
** strains (a position error over ds^2) a / ds^2.
*/
static double energy_floor(const rl_sim *sim) {
  double strain = sim->p.method == RL_BDF ? fmax(1e-6, 3 * sim->p.rtol) : 1e-6, f = 0;
  for (size_t i = 0; i < sim->nrods; i++) {
    rl_moduli md = rl_rod_moduli(sim->rods[i]);
    double ds = rl_rod_ds(sim->rods[i]);
    double a = fmax(md.a[0], fmax(md.a[1], md.a[2]));
    f += strain * strain * (fmax(md.b[2], 1e-300) + a / (ds * ds)) * ds *
         (double)rl_rod_n(sim->rods[i]);
  }
  return f;
}

int rl_sim_check_state(rl_sim *sim, double dt, rl_err *err) {
  rl_energy e;
  int rc = rl_sim_energy(sim, &e, NULL, err);
  if (rc) return rc;
  if (!isfinite(e.total)) return rl_sim_unstable(sim, dt, "the energy is not finite", err);
  /* M34: with no Omega depending on time the flow is a gradient flow */
  if (sim->autonomous && e.total > 2 * sim->e_min + energy_floor(sim)) {
    char what[160];
    snprintf(what, sizeof what, "the energy rose from %.6g to %.6g although no Omega "
             "depends on time", sim->e_min, e.total);
    return rl_sim_unstable(sim, dt, what, err);
  }
  if (e.total < sim->e_min) sim->e_min = e.total;
  if (dt == 0) return RL_OK;
  if ((rc = compute_flow(sim, sim->t, err))) return rc;
  for (size_t i = 0; i < sim->nrods; i++) {
    const double ds = rl_rod_ds(sim->rods[i]);
    const double *u = sim->u + 3 * sim->offset[i], *w = sim->w + 3 * sim->offset[i];
    for (size_t k = 0; k < rl_rod_n(sim->rods[i]); k++) {
      char what[160];
      if (!(rl_dot3(u + 3 * k, u + 3 * k) * dt * dt <= ds * ds))
        snprintf(what, sizeof what, "node %zu of rod %zu would move more than ds in one step",
                 k + 1, i + 1);
      else if (!(rl_dot3(w + 3 * k, w + 3 * k) * dt * dt <= 1))
        snprintf(what, sizeof what, "the frame of node %zu of rod %zu would turn %.3g rad "
                 "in one step", k + 1, i + 1, sqrt(rl_dot3(w + 3 * k, w + 3 * k)) * dt);
      else
        continue;
      return rl_sim_unstable(sim, dt, what, err);
    }
  }
  return RL_OK;
}

int rl_sim_step(rl_sim *sim, long nsteps, rl_err *err) {
  sim->at_root = 0;
  if (nsteps <= 0) return RL_OK;
  /* M34 holds for a gradient flow: no Omega of time, no load or motor */
  sim->autonomous = !rl_sim_has_outside(sim);
  for (size_t i = 0; i < sim->nrods; i++)
    if (rl_rod_omega_kind(sim->rods[i]) != RL_OMEGA_CONST) sim->autonomous = 0;
  if (rl_sim_changed_outside(sim)) { /* a new trajectory starts here */
    sim->e_min = INFINITY;
    sim->have_prev = sim->reversals = 0;
    for (size_t i = 0; i < sim->nrods; i++) {
      int rc = rod_finite(sim->rods[i], i, err);
      if (rc) return rc;
    }
  }
  return sim->p.method == RL_BDF ? rl_bdf_step(sim, nsteps, err)
                                 : rl_euler_step(sim, nsteps, err);
}

int rl_sim_show(rl_sim *sim, double t, rl_err *err) {
  if (sim->p.method == RL_BDF) return rl_bdf_show(sim, t, err);
  if (t != sim->t)
    return rl_err_set(err, RL_EINVAL, "method \"euler\" has states at multiples of dt only; "
                      "t = %.9g s is not the current %.9g s", t, sim->t);
  return RL_OK;
}

void rl_sim_show_span(const rl_sim *sim, double *t0, double *t1) {
  if (sim->p.method == RL_BDF) {
    rl_bdf_span(sim, t0, t1);
    return;
  }
  *t0 = *t1 = sim->t;
}

int rl_sim_set_loads(rl_sim *sim, rl_loads *loads, rl_err *err) {
  for (size_t i = 0; i < sim->nrods; i++) {
    if (sim->rods[i] != rl_loads_rod(loads)) continue;
    if (!sim->ext && !(sim->ext = calloc(6 * sim->nodes, sizeof *sim->ext)))
      return rl_err_set(err, RL_ENOMEM, "no memory for the loads");
    sim->loads[i] = loads;
    sim->forces_valid = sim->flow_valid = 0;
    return RL_OK;
  }
  return rl_err_set(err, RL_EINVAL, "the loads are of a rod that is not in this sim");
}

int rl_sim_set_contact(rl_sim *sim, const rl_contact *c, rl_err *err) {
  int rc = rl_param_check(&rl_contact_param_set, c, 0, err);
  if (rc) return rl_err_wrap(err, "contact"), rc;
  sim->p.contact = *c;
  sim->forces_valid = sim->flow_valid = 0;
  return RL_OK;
}

rl_contact rl_sim_contact(const rl_sim *sim) { return sim->p.contact; }

const rl_loads *rl_sim_loads(const rl_sim *sim, size_t rod) {
  return rod < sim->nrods ? sim->loads[rod] : NULL;
}

size_t rl_sim_nclamps(const rl_sim *sim) {
  size_t k = 0;
  for (size_t i = 0; i < sim->nrods; i++)
    if (sim->loads[i]) k += rl_loads_nclamps(sim->loads[i]);
  return k;
}

int rl_sim_has_outside(const rl_sim *sim) {
  for (size_t i = 0; i < sim->nrods; i++)
    if (sim->loads[i] && (rl_loads_count(sim->loads[i]) || rl_loads_nclamps(sim->loads[i])))
      return 1;
  return sim->p.contact.distance > 0;
}

int rl_sim_reactions(rl_sim *sim, const rl_reaction **re, size_t *n, rl_err *err) {
  *re = NULL;
  *n = 0;
  int rc = compute_flow(sim, sim->t, err);
  if (rc) return rc;
  *re = sim->reactions;
  *n = sim->nclamps;
  return RL_OK;
}

int rl_sim_work_get(rl_sim *sim, rl_sim_work *w, rl_err *err) {
  int rc = compute_flow(sim, sim->t, err);
  if (rc == RL_OK) *w = sim->work;
  return rc;
}
