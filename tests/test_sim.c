/*
** Time stepping (docs/model.md M19-M20, M33-M34) and the
** thesis Table 4.3 standard case.
*/
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "fixtures.h"
#include "kernel/stokes.h"
#include "step/run.h"
#include "step/sim.h"

/* The error of the last rl_sim_step. */
static rl_err last_err;

#define PI 3.14159265358979323846

/* A stretched two-node rod, by hand: g1 = b3 delta e3 = -g2, no torque, so
   after one step X1 = dt u1 with mu u1 = g1 (H1(0) - H1(L) - L^2 H2(L)). */
static void test_two_nodes_by_hand(void) {
  double delta = 0.05, ds = 0.1, L = ds * (1 + delta), b3 = 0.8, mu = 8.9e-8, eps = 0.5, dt = 1e-7;
  double x[6] = {0, 0, 0, 0, 0, L}, d[18] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  rl_rod *rod = rl_rod_new_points(2, ds, x, d, NULL);
  rl_sim_params p = {mu, eps, dt};
  rl_sim *sim = rl_sim_new(&p, &rod, 1, NULL);
  rl_energy e;
  rl_sim_energy(sim, &e, NULL, NULL);
  CHECK_CLOSE(e.stretch, 0.5 * b3 * delta * delta * ds, 1e-12);
  CHECK(e.bend == 0 && e.twist == 0 && e.shear == 0, "only stretch energy");
  rl_kernel k0, kL;
  rl_kernel_eval(0, eps, &k0);
  rl_kernel_eval(L * L, eps, &kL);
  double u1 = b3 * delta * (k0.h1 - kL.h1 - L * L * kL.h2) / mu;
  CHECK(rl_sim_step(sim, 1, &last_err) == RL_OK, "one step");
  const double *xn = rl_rod_positions(rod);
  CHECK_CLOSE(xn[2] / (dt * u1), 1.0, 1e-12);
  CHECK_CLOSE(xn[5], L - dt * u1, 1e-15);
  CHECK(xn[0] == 0 && xn[1] == 0 && xn[3] == 0 && xn[4] == 0, "stays on the axis");
  CHECK(rl_sim_steps(sim) == 1 && rl_sim_time(sim) == dt, "t = dt after one step");
  rl_sim_free(sim);
  rl_rod_free(rod);
}

/* Rodrigues: a frame turned by |w| dt about w. */
static void test_rodrigues(void) {
  double d[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, w[3] = {0, 0, 2};
  rl_frame_rotate(d, w, 0.25); /* 0.5 rad about z */
  CHECK_CLOSE(d[0], cos(0.5), 1e-15);
  CHECK_CLOSE(d[1], sin(0.5), 1e-15);
  CHECK_CLOSE(d[3], -sin(0.5), 1e-15);
  CHECK(d[8] == 1, "D3 along the axis stays");
}

/* A stop function that watches the energy: counts rises, never stops. */
typedef struct watch {
  double prev;
  int rises, calls;
} watch;

static int watch_energy(void *ctx, rl_sim *sim, int *stop, rl_err *err) {
  watch *w = ctx;
  rl_energy e;
  int rc = rl_sim_energy(sim, &e, NULL, err);
  if (e.total > w->prev) w->rises++;
  w->prev = e.total;
  w->calls++;
  *stop = 0;
  return rc;
}

/* Table 4.3 standard case: straight rod, Omega = (1, 0, pi/2), mu = 8.9e-8;
   the energy first drops to 1e-2 after 5405 completed steps (the thesis
   prints iStep = 5406, docs/model.md). The energy never rises. */
static void test_table_4_3_standard(void) {
  rl_rod *rod = rl_rod_new_straight(100, 0.1, 0, NULL);
  double om[3] = {1, 0, PI / 2};
  rl_rod_set_omega_const(rod, om, NULL);
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, &rod, 1, NULL);
  rl_sim_set_threads(sim, 2, NULL);
  watch w = {INFINITY, 0, 0};
  rl_run_opts o;
  rl_run_opts_init(&o);
  o.steps = 20000;
  o.energy_stop = 1;
  o.energy_below = 1e-2;
  o.stop = watch_energy;
  o.stop_ctx = &w;
  rl_run_result r;
  CHECK(rl_run(sim, &o, &r, &last_err) == RL_OK, "%s", last_err.msg);
  CHECK(rl_sim_steps(sim) == 5405 && r.steps == 5405, "completed steps %ld", rl_sim_steps(sim));
  CHECK(strcmp(r.reason, "energy_below") == 0, "reason %s", r.reason);
  CHECK(w.rises == 0 && w.calls == 5405, "energy rose %d times in %d checks", w.rises, w.calls);
  rl_sim_free(sim);
  rl_rod_free(rod);
}

/* A point tether S = 50 at mu = 8.9e-8: dt S/(4 pi mu eps) ~ 9 > 2. */
static void test_blowup_detected(void) {
  rl_rod *rod = rl_rod_new_straight(150, 0.1, 0, NULL);
  double om[3] = {4.4, 0, 5.7188}, anchor[3] = {0, 0, 0};
  rl_rod_set_omega_const(rod, om, NULL);
  rl_rod_add_tether(rod, 0, 50, anchor, NULL);
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, &rod, 1, NULL);
  int rc = rl_sim_step(sim, 5000, &last_err);
  CHECK(rc == RL_EUNSTABLE, "rc %d", rc);
  CHECK(rl_sim_steps(sim) < 500, "stopped at step %ld", rl_sim_steps(sim));
  CHECK(strstr(last_err.msg, "tether") != NULL, "message: %s", last_err.msg);
  CHECK(strstr(last_err.msg, "step") != NULL, "message names the step");
  rl_energy e;
  rl_sim_energy(sim, &e, NULL, NULL);
  CHECK(isfinite(e.total), "the state left is the last finite one");
  rl_sim_free(sim);
  /* the same tether at mu = 8.9e-7 is stable */
  rl_rod *r2 = rl_rod_new_straight(150, 0.1, 0, NULL);
  rl_rod_set_omega_const(r2, om, NULL);
  rl_rod_add_tether(r2, 0, 50, anchor, NULL);
  rl_sim_params p2 = {8.9e-7, 0.5, 1e-7};
  sim = rl_sim_new(&p2, &r2, 1, NULL);
  CHECK(rl_sim_step(sim, 2000, &last_err) == RL_OK, "mu = 8.9e-7 stays stable: %s", last_err.msg);
  rl_sim_free(sim);
  rl_rod_free(rod);
  rl_rod_free(r2);
}

/* Two rods in one flow: each feels the other, and the sum is symmetric. */
static void test_two_rods(void) {
  rl_rod *a = rl_rod_new_straight(20, 0.1, 0, NULL), *b = rl_rod_new_straight(20, 0.1, 0, NULL);
  double om[3] = {1, 0, PI / 2};
  rl_rod_set_omega_const(a, om, NULL);
  double *xb = rl_rod_positions_mut(b);
  for (int k = 0; k < 20; k++) xb[3 * k] += 1.0;
  rl_rod *both[2] = {a, b};
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, both, 2, NULL);
  CHECK(rl_sim_nodes(sim) == 40, "nodes %zu", rl_sim_nodes(sim));
  const double *u = rl_sim_velocities(sim, NULL);
  double ub = 0;
  for (int k = 20; k < 40; k++) ub = fmax(ub, fabs(u[3 * k]) + fabs(u[3 * k + 1]) + fabs(u[3 * k + 2]));
  CHECK(ub > 0, "the stress-free rod is moved by its neighbour's flow");
  rl_energy tot, per[2];
  rl_sim_energy(sim, &tot, per, NULL);
  CHECK(per[1].total < 1e-28 && tot.total == per[0].total + per[1].total, "energy split per rod");
  rl_rod *dup[2] = {a, a};
  CHECK(rl_sim_new(&p, dup, 2, NULL) == NULL, "a rod twice is refused");
  rl_sim_free(sim);
  rl_rod_free(a);
  rl_rod_free(b);
}

static void test_bad_params(void) {
  rl_rod *rod = rl_rod_new_straight(10, 0.1, 0, NULL);
  rl_sim_params bad[] = {{0, 0.5, 1e-7}, {8.9e-8, 0, 1e-7}, {8.9e-8, 0.5, 0}, {8.9e-8, 0.5, -1},
                         {NAN, 0.5, 1e-7}};
  static const char *const key[] = {"'mu'", "'eps'", "'dt'", "'dt'", "'mu'"};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    rl_err err;
    CHECK(rl_sim_new(&bad[i], &rod, 1, &err) == NULL && err.code == RL_EINVAL &&
          strstr(err.msg, key[i]), "bad params %zu refused, naming %s: %s", i, key[i], err.msg);
  }
  rl_rod *twice[2] = {rod, rod};
  rl_err err;
  CHECK(rl_sim_new(&bad[0], twice, 0, &err) == NULL, "no rods");
  rl_sim_params good = {8.9e-8, 0.5, 1e-7};
  CHECK(rl_sim_new(&good, twice, 2, &err) == NULL && strstr(err.msg, "rods[2] is rods[1] again"),
        "%s", err.msg);
  rl_rod_free(rod);
}

static void test_callback_failure(void) {
  rl_rod *rod = rl_rod_new_straight(10, 0.1, 0, NULL);
  failing_omega_ctx calls = {0, 3};
  rl_rod_set_omega_fn(rod, failing_omega, &calls);
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, &rod, 1, NULL);
  int rc = rl_sim_step(sim, 10, &last_err);
  CHECK(rc == RL_ECALLBACK, "rc %d", rc);
  CHECK(rl_sim_steps(sim) == 3, "three steps completed before the failure: %ld", rl_sim_steps(sim));
  CHECK(strstr(last_err.msg, "Omega(s,t) of rod 1 failed at step 3") &&
        strstr(last_err.msg, ": no Omega after 3 calls"), "the sim says where, Omega why: %s",
        last_err.msg);
  rl_sim_free(sim);
  rl_rod_free(rod);
}

static void test_interrupt(void) {
  rl_rod *rod = rl_rod_new_straight(10, 0.1, 0, NULL);
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, &rod, 1, NULL);
  static volatile sig_atomic_t flag = 1;
  rl_sim_set_interrupt(sim, &flag);
  CHECK(rl_sim_step(sim, 10, &last_err) == RL_EINTERRUPT, "interrupt honoured");
  CHECK(flag == 0 && rl_sim_steps(sim) == 0, "flag cleared, no step taken");
  CHECK(rl_sim_step(sim, 10, &last_err) == RL_OK && rl_sim_steps(sim) == 10, "goes on after");
  rl_sim_free(sim);
  rl_rod_free(rod);
}

/* A sink that remembers the steps it recorded and how the run finished. */
typedef struct log_sink {
  long steps[64];
  int nrec, finished, fail_at;
  char why[256];
} log_sink;

static int log_record(void *ctx, rl_sim *sim, rl_err *err) {
  log_sink *l = ctx;
  if (l->nrec == l->fail_at) return rl_err_set(err, RL_EIO, "disk full");
  if (l->nrec < 64) l->steps[l->nrec] = rl_sim_steps(sim);
  l->nrec++;
  return RL_OK;
}

static int log_finish(void *ctx, rl_sim *sim, const char *why, rl_err *err) {
  log_sink *l = ctx;
  l->finished++;
  snprintf(l->why, sizeof l->why, "%s", why ? why : "(null)");
  return RL_OK;
}

static int stop_at_7(void *ctx, rl_sim *sim, int *stop, rl_err *err) {
  *stop = rl_sim_steps(sim) >= 7;
  return RL_OK;
}

static int stop_fails(void *ctx, rl_sim *sim, int *stop, rl_err *err) {
  *stop = 0;
  return rl_sim_steps(sim) >= 4 ? rl_err_set(err, RL_ECALLBACK, "boom") : RL_OK;
}

/* The run loop by hand: bounds, criteria, the record cadence, and the last
   good state kept when a run fails. */
static void test_run(void) {
  rl_rod *rod = rl_rod_new_straight(10, 0.1, 0, NULL);
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, &rod, 1, NULL);
  rl_run_opts o;
  rl_run_result r;
  log_sink l = {.fail_at = -1};
  rl_sink sink = {&l, log_record, log_finish};

  rl_run_opts_init(&o);
  CHECK(rl_run(sim, &o, &r, &last_err) == RL_EINVAL &&
        strstr(last_err.msg, "give 't_end', 'steps' or a 'stop' criterion"), "%s", last_err.msg);
  o.steps = 5;
  o.t_end = 1e-6;
  CHECK(rl_run_check(sim, &o, &last_err) == RL_EINVAL && strstr(last_err.msg, "not both"), "both");
  o.t_end = NAN;
  o.check_every = 0;
  CHECK(rl_run_check(sim, &o, &last_err) == RL_EINVAL && strstr(last_err.msg, "'check_every'"),
        "%s", last_err.msg);
  o.check_every = 1;
  o.steps = -1;
  o.energy_stop = 1;
  o.energy_below = NAN;
  CHECK(rl_run_check(sim, &o, &last_err) == RL_EINVAL && strstr(last_err.msg, "nan"),
        "NaN criterion refused: %s", last_err.msg);

  /* records at the start, every 3 steps and at the end; a stop at step 7 */
  rl_run_opts_init(&o);
  o.stop = stop_at_7;
  o.sink = &sink;
  o.every = 3;
  CHECK(rl_run(sim, &o, &r, &last_err) == RL_OK && strcmp(r.reason, "stop") == 0, "stop");
  CHECK(l.nrec == 4 && l.steps[0] == 0 && l.steps[1] == 3 && l.steps[2] == 6 && l.steps[3] == 7,
        "records %d: %ld %ld %ld %ld", l.nrec, l.steps[0], l.steps[1], l.steps[2], l.steps[3]);
  CHECK(l.finished == 1 && strcmp(l.why, "stop") == 0, "finished once: %s", l.why);

  /* t_end counts from t = 0; steps from now */
  rl_run_opts_init(&o);
  o.t_end = 2e-6;
  CHECK(rl_run(sim, &o, &r, NULL) == RL_OK && rl_sim_steps(sim) == 20 && r.steps == 13 &&
        strcmp(r.reason, "t_end") == 0, "t_end");
  o.t_end = 1e-6;
  CHECK(rl_run(sim, &o, &r, &last_err) == RL_EINVAL && strstr(last_err.msg, "before"), "past");
  rl_run_opts_init(&o);
  o.steps = 5;
  CHECK(rl_run(sim, &o, &r, NULL) == RL_OK && rl_sim_steps(sim) == 25, "steps");

  /* a failing stop function: the error says where and why, the last good
     state is recorded and the sink told */
  memset(&l, 0, sizeof l);
  l.fail_at = -1;
  rl_run_opts_init(&o);
  o.steps = 100;
  o.stop = stop_fails;
  o.check_every = 2;
  o.sink = &sink;
  o.every = 1000;
  CHECK(rl_run(sim, &o, &r, &last_err) == RL_ECALLBACK, "failure");
  CHECK(strstr(last_err.msg, "the stop function failed at step 25") && strstr(last_err.msg, "boom"),
        "%s", last_err.msg);
  CHECK(l.nrec == 1 && l.finished == 1 && strstr(l.why, "boom"), "%d records, why %s", l.nrec, l.why);

  /* a sink that fails: the run ends with its error */
  memset(&l, 0, sizeof l);
  l.fail_at = 2;
  rl_run_opts_init(&o);
  o.steps = 100;
  o.sink = &sink;
  o.every = 10;
  CHECK(rl_run(sim, &o, &r, &last_err) == RL_EIO && strstr(last_err.msg, "disk full"), "io");
  CHECK(l.nrec == 2 && l.finished == 1 && rl_sim_steps(sim) == 40, "stopped at the failed record");
  rl_run_opts_init(&o);
  o.steps = LONG_MAX - 39;
  CHECK(rl_run_check(sim, &o, &last_err) == RL_EINVAL && strstr(last_err.msg, "past"),
        "steps overflow refused: %s", last_err.msg);
  rl_sim_free(sim);
  rl_rod_free(rod);
}

/* The sim's cache follows the rods: a query and then a step make one
   Stokes sum; a change of a rod makes a new one. */
static void test_cache(void) {
  rl_rod *rod = rl_rod_new_straight(10, 0.1, 0, NULL);
  double om[3] = {1, 0, 0};
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, &rod, 1, NULL);
  rl_sim_velocities(sim, NULL);
  rl_sim_energy(sim, NULL, NULL, NULL);
  rl_sim_step(sim, 1, NULL);
  CHECK(rl_sim_stats_get(sim).flow_evaluations == 1, "one sum for a query and a step: %ld",
        rl_sim_stats_get(sim).flow_evaluations);
  const double *u = rl_sim_velocities(sim, NULL);
  CHECK(u && fabs(u[5]) < 1e-9 && rl_sim_stats_get(sim).flow_evaluations == 2,
        "a straight rod rests");
  rl_rod_set_omega_const(rod, om, NULL);
  u = rl_sim_velocities(sim, NULL);
  CHECK(u && fabs(u[4]) > 1e-3 && rl_sim_stats_get(sim).flow_evaluations == 3,
        "new Omega, new flow");
  rl_rod_positions_mut(rod)[0] += 0.01;
  rl_sim_velocities(sim, NULL);
  CHECK(rl_sim_stats_get(sim).flow_evaluations == 4, "moved node, new flow");
  rl_sim_free(sim);
  rl_rod_free(rod);
}

/* Issue 11: a twist-dominated run (a3 = 1, Omega = (0, 0, 5), dt = 1e-7)
   blows up at once (its energy climbed from 124 to 1359 and the run was
   reported a success): now an error naming twist, with its rate. */
static void test_twist_unstable(void) {
  rl_rod *rod = rl_rod_new_straight(100, 0.1, 0, NULL);
  rl_moduli md = rl_rod_moduli(rod);
  md.a[2] = 1;
  rl_rod_set_moduli(rod, &md, NULL);
  double om[3] = {0, 0, 5};
  rl_rod_set_omega_const(rod, om, NULL);
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, &rod, 1, NULL);
  int rc = rl_sim_step(sim, 2000, &last_err);
  CHECK(rc == RL_EUNSTABLE, "twist run unstable: rc %d", rc);
  const char *at = strstr(last_err.msg, "dt*rate = ");
  double v = 0;
  CHECK(strstr(last_err.msg, "mode of this state is twist") && at &&
        sscanf(at, "dt*rate = %lf", &v) == 1 && v > 2, "names twist, dt*rate %g > 2: %s", v,
        last_err.msg);
  rl_sim_free(sim);
  rl_rod_free(rod);
}

/* Issue 11: the diagnosis blamed dt or the shear springs with a figure
   below the documented limit; Sim 7 (mu / 10) gets the figure of the mode
   that breaks, above 2. */
static void test_diagnosis_figure(void) {
  rl_rod *rod = rl_rod_new_straight(100, 0.1, 0, NULL);
  double om[3] = {1, 0, PI / 2};
  rl_rod_set_omega_const(rod, om, NULL);
  rl_sim_params p = {8.9e-9, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, &rod, 1, NULL);
  int rc = rl_sim_step(sim, 1000, &last_err);
  const char *at = strstr(last_err.msg, "dt*rate = ");
  double v = 0;
  CHECK(rc == RL_EUNSTABLE && at && sscanf(at, "dt*rate = %lf", &v) == 1 && v > 2 && v < 4 &&
        (strstr(last_err.msg, "is shear") || strstr(last_err.msg, "is stretch")),
        "shear/stretch, 2 < dt*rate %g < 4: %s", v, last_err.msg);
  rl_sim_free(sim);
  rl_rod_free(rod);
}

/* Issue 11: a rod with infinite positions was accepted. */
static void test_infinite_positions(void) {
  rl_err err;
  CHECK(rl_rod_new_straight(100, 0.1, 1e308, &err) == NULL && strstr(err.msg, "'perturb'"),
        "perturb = 1e308 refused: %s", err.msg);
  rl_rod *rod = rl_rod_new_straight(10, 0.1, 0, NULL);
  rl_rod_positions_mut(rod)[14] = INFINITY;
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  CHECK(rl_sim_new(&p, &rod, 1, &err) == NULL && strstr(err.msg, "node 5"),
        "a sim of an infinite rod refused: %s", err.msg);
  rl_rod_positions_mut(rod)[14] = 0.4;
  rl_sim *sim = rl_sim_new(&p, &rod, 1, NULL);
  rl_rod_positions_mut(rod)[14] = NAN;
  CHECK(rl_sim_step(sim, 1, &err) == RL_EINVAL && strstr(err.msg, "node 5") &&
        rl_sim_steps(sim) == 0, "a rod made infinite later is refused: %s", err.msg);
  rl_sim_free(sim);
  rl_rod_free(rod);
}

/* Omega(s, t) = min(t / 2e-6, 1) (4.4, 0, 5.7188): ramped up from zero. */
static int ramp_omega(void *ctx, size_t n, const double *s, double t, double *om,
                      rl_err *err) {
  double f = fmin(t / 2e-6, 1);
  for (size_t i = 0; i < n; i++) {
    om[3 * i] = 4.4 * f;
    om[3 * i + 1] = 0;
    om[3 * i + 2] = 5.7188 * f;
  }
  return RL_OK;
}

static rl_rod *stiff_rod(void) {
  rl_rod *rod = rl_rod_new_straight(50, 0.1, 0, NULL);
  rl_moduli md = rl_rod_moduli(rod);
  for (int c = 0; c < 3; c++) md.a[c] = 3.5e-2;
  rl_rod_set_moduli(rod, &md, NULL);
  return rod;
}

/* Issue 11: stable runs were stopped as unstable because the blow-up test
   compared with the first energy the sim ever saw (E = 0 here, so E > 1
   was "a million-fold"): an Omega ramped up from zero, and an Omega set
   after a first run on a straight rod. */
static void test_stable_runs_not_stopped(void) {
  rl_rod *rod = stiff_rod();
  rl_rod_set_omega_fn(rod, ramp_omega, NULL);
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, &rod, 1, NULL);
  rl_energy e;
  double e_max = 0;
  int rc = RL_OK;
  for (int k = 0; k < 300 && rc == RL_OK; k++) {
    rc = rl_sim_step(sim, 1, &last_err);
    rl_sim_energy(sim, &e, NULL, NULL);
    e_max = fmax(e_max, e.total);
  }
  CHECK(rc == RL_OK && e_max > 1, "ramped Omega runs on (E up to %g): %s", e_max,
        rc ? last_err.msg : "");
  rl_sim_free(sim);
  rl_rod_free(rod);

  rod = stiff_rod();
  sim = rl_sim_new(&p, &rod, 1, NULL);
  CHECK(rl_sim_step(sim, 10, &last_err) == RL_OK, "straight rod at rest");
  double om[3] = {4.4, 0, 5.7188};
  rl_rod_set_omega_const(rod, om, NULL);
  rl_sim_energy(sim, &e, NULL, NULL);
  rc = rl_sim_step(sim, 2000, &last_err);
  CHECK(rc == RL_OK && e.total > 1, "Omega set after a first run (E = %g): %s", e.total,
        rc ? last_err.msg : "");
  rl_sim_free(sim);
  rl_rod_free(rod);
}

/* A load, a motor and an Omega that always fail. */
static int failing_load(void *ctx, size_t n, const double *x, double t, double *out,
                        rl_err *err) {
  return rl_err_set(err, RL_ECALLBACK, "no load");
}
static int failing_motor(void *ctx, double t, double *value, rl_err *err) {
  return rl_err_set(err, RL_ECALLBACK, "no rate");
}
static int always_failing_omega(void *ctx, size_t n, const double *s, double t, double *om,
                                rl_err *err) {
  return rl_err_set(err, RL_ECALLBACK, "no Omega");
}
static int stop_always_fails(void *ctx, rl_sim *sim, int *stop, rl_err *err) {
  *stop = 0;
  return rl_err_set(err, RL_ECALLBACK, "no stop");
}

/* Every entry point that evaluates the sim, with err = NULL: the failure's
   code, never RL_OK (err.h: a NULL rl_err never turns a failure into success). */
static void null_err_entry_points(rl_sim *sim, int forces_fail, const char *what) {
  const long steps = rl_sim_steps(sim);
  rl_energy e;
  rl_sim_parts parts;
  rl_sim_work w;
  const rl_reaction *re;
  size_t nre;
  double v, pt[3] = {1, 1, 1}, u[3];
  CHECK(rl_sim_step(sim, 1, NULL) == RL_ECALLBACK, "%s: step", what);
  CHECK(rl_sim_steps(sim) == steps, "%s: no step taken", what);
  CHECK(rl_sim_energy(sim, &e, NULL, NULL) == (forces_fail ? RL_ECALLBACK : RL_OK),
        "%s: energy", what);
  CHECK((rl_sim_forces(sim, NULL) == NULL) == forces_fail, "%s: forces", what);
  CHECK((rl_sim_torques(sim, NULL) == NULL) == forces_fail, "%s: torques", what);
  CHECK(rl_sim_velocities(sim, NULL) == NULL, "%s: velocities", what);
  CHECK(rl_sim_angular_velocities(sim, NULL) == NULL, "%s: angular velocities", what);
  CHECK(rl_sim_velocity_parts(sim, &parts, NULL) == RL_ECALLBACK, "%s: parts", what);
  CHECK(rl_sim_power(sim, &v, NULL, NULL, NULL) == RL_ECALLBACK, "%s: power", what);
  CHECK(rl_sim_flow_at(sim, 1, pt, u, NULL, NULL) == RL_ECALLBACK, "%s: flow_at", what);
  CHECK(rl_sim_reactions(sim, &re, &nre, NULL) == RL_ECALLBACK, "%s: reactions", what);
  CHECK(rl_sim_work_get(sim, &w, NULL) == RL_ECALLBACK, "%s: work", what);
  CHECK(rl_sim_mobility_condition(sim, &v, NULL, NULL, NULL) == RL_ECALLBACK, "%s: condition",
        what);
  rl_run_opts o;
  rl_run_result r;
  rl_run_opts_init(&o);
  o.steps = 3;
  CHECK(rl_run(sim, &o, &r, NULL) == RL_ECALLBACK, "%s: run", what);
}

static void test_null_err(void) {
  rl_sim_params pe = {8.9e-8, 0.5, 1e-7}, pb = {8.9e-8, 0.5, 0, RL_BDF};
  for (int bdf = 0; bdf <= 1; bdf++) {
    const rl_sim_params *p = bdf ? &pb : &pe;
    rl_rod *rod = rl_rod_new_straight(6, 0.1, 0, NULL);
    rl_loads *loads = rl_loads_new(rod, NULL);
    rl_sim *sim = rl_sim_new(p, &rod, 1, NULL);
    rl_sim_set_loads(sim, loads, NULL);
    rl_load ld = {RL_LOAD_FORCE, 2, {0, 0, 0}, failing_load, NULL};
    rl_loads_add(loads, &ld, NULL);
    null_err_entry_points(sim, 1, bdf ? "bdf, a failing load" : "euler, a failing load");
    rl_sim_free(sim);
    rl_loads_free(loads);

    loads = rl_loads_new(rod, NULL);
    sim = rl_sim_new(p, &rod, 1, NULL);
    rl_sim_set_loads(sim, loads, NULL);
    rl_clamp c;
    rl_clamp_init(&c, rod, 0);
    c.motor = RL_MOTOR_RATE;
    c.axis[2] = 1;
    c.fn = failing_motor;
    rl_loads_clamp(loads, &c, NULL);
    null_err_entry_points(sim, 0, bdf ? "bdf, a failing motor" : "euler, a failing motor");
    rl_sim_free(sim);
    rl_loads_free(loads);

    sim = rl_sim_new(p, &rod, 1, NULL);
    rl_rod_set_omega_fn(rod, always_failing_omega, NULL);
    null_err_entry_points(sim, 1, bdf ? "bdf, a failing Omega" : "euler, a failing Omega");
    double g[18], m[18], eseg[5], om[3];
    rl_energy eu;
    CHECK(rl_rod_forces(rod, 0, g, m, &eu, NULL) == RL_ECALLBACK, "rl_rod_forces");
    CHECK(rl_rod_forces_torque(rod, 0, RL_TORQUE_THESIS, g, m, &eu, NULL) == RL_ECALLBACK,
          "rl_rod_forces_torque");
    CHECK(rl_rod_segment_energy(rod, 0, eseg, NULL) == RL_ECALLBACK, "rl_rod_segment_energy");
    CHECK(rl_rod_omega(rod, 0.1, 0, om, NULL) == RL_ECALLBACK, "rl_rod_omega");
    rl_sim_free(sim);

    /* a failing stop function, the sim itself fine */
    rl_rod_set_omega_const(rod, (double[3]){0, 0, 0}, NULL);
    sim = rl_sim_new(p, &rod, 1, NULL);
    rl_run_opts o;
    rl_run_result r;
    rl_run_opts_init(&o);
    o.steps = 3;
    o.stop = stop_always_fails;
    CHECK(rl_run(sim, &o, &r, NULL) == RL_ECALLBACK, "%s: a failing stop function",
          bdf ? "bdf" : "euler");
    CHECK(rl_sim_show(sim, -1, NULL) == RL_EINVAL, "show outside");
    CHECK(rl_sim_set_clock(sim, -1, 0, NULL) == RL_EINVAL, "set_clock");
    rl_contact bad = {-1, 0};
    CHECK(rl_sim_set_contact(sim, &bad, NULL) == RL_EINVAL, "set_contact");
    rl_sim_free(sim);
    rl_rod_free(rod);
  }
}

/* A motor and a load that change the loads they are part of. */
static int clamping_motor(void *ctx, double t, double *value, rl_err *err) {
  rl_loads *l = ctx;
  rl_clamp c;
  rl_clamp_init(&c, rl_loads_rod(l), 3);
  *value = 1000;
  return rl_loads_clamp(l, &c, err);
}
static int loading_load(void *ctx, size_t n, const double *x, double t, double *out,
                        rl_err *err) {
  rl_load ld = {RL_LOAD_FORCE, 2, {1e-3, 0, 0}, NULL, NULL};
  return rl_loads_add(ctx, &ld, err);
}

/* Changing the loads inside their own evaluation is refused with a message
   (it moved the arrays being read: a use after free under ASan); outside it
   is as before. */
static void test_loads_changed_in_callback(void) {
  rl_rod *rod = rl_rod_new_straight(6, 0.1, 0, NULL);
  rl_loads *loads = rl_loads_new(rod, NULL);
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, &rod, 1, NULL);
  rl_sim_set_loads(sim, loads, NULL);
  rl_clamp c;
  rl_clamp_init(&c, rod, 0);
  c.motor = RL_MOTOR_RATE;
  c.axis[2] = 1;
  c.fn = clamping_motor;
  c.ctx = loads;
  CHECK(rl_loads_clamp(loads, &c, &last_err) == RL_OK, "a motor clamp: %s", last_err.msg);
  int rc = rl_sim_step(sim, 2, &last_err);
  CHECK(rc == RL_ECALLBACK && strstr(last_err.msg, "cannot clamp a node while the rod's loads "
                                     "are being evaluated"), "rc %d: %s", rc, last_err.msg);
  CHECK(rl_loads_nclamps(loads) == 1, "no clamp added: %zu", rl_loads_nclamps(loads));
  rl_sim_free(sim);
  rl_loads_free(loads);

  loads = rl_loads_new(rod, NULL);
  sim = rl_sim_new(&p, &rod, 1, NULL);
  rl_sim_set_loads(sim, loads, NULL);
  rl_load ld = {RL_LOAD_FORCE, 1, {0, 0, 0}, loading_load, loads};
  rl_loads_add(loads, &ld, NULL);
  rc = rl_sim_step(sim, 2, &last_err);
  CHECK(rc == RL_ECALLBACK && strstr(last_err.msg, "cannot add a load while"), "rc %d: %s", rc,
        last_err.msg);
  CHECK(rl_loads_count(loads) == 1, "no load added: %zu", rl_loads_count(loads));
  rl_load more = {RL_LOAD_FORCE, 2, {1e-3, 0, 0}, NULL, NULL};
  CHECK(rl_loads_add(loads, &more, NULL) == RL_OK, "outside an evaluation a load is added");
  rl_sim_free(sim);
  rl_loads_free(loads);
  rl_rod_free(rod);
}

int main(void) {
  test_two_nodes_by_hand();
  test_rodrigues();
  test_table_4_3_standard();
  test_blowup_detected();
  test_two_rods();
  test_bad_params();
  test_callback_failure();
  test_interrupt();
  test_run();
  test_cache();
  test_twist_unstable();
  test_diagnosis_figure();
  test_infinite_positions();
  test_stable_runs_not_stopped();
  test_null_err();
  test_loads_changed_in_callback();
  return check_report("test_sim");
}
