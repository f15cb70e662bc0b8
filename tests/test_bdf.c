/*
** method = "bdf" (docs/model.md M36-M38): convergence against Richardson-
** extrapolated forward Euler, tolerance proportionality, frames, t_end hit
** exactly, the energy crossing located by root finding, records at fixed
** times, tethers too stiff for Euler, several rods, waves and Lua-like
** Omega functions, interrupts, callback failures, stats, determinism.
*/
#include <limits.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "fixtures.h"
#include "step/run.h"
#include "step/sim.h"

#define PI 3.14159265358979323846

static rl_err last_err;

/* The Table 4.3 standard rod: M = 100, Omega = (1, 0, pi/2). */
static rl_rod *standard_rod(void) {
  rl_rod *rod = rl_rod_new_straight(100, 0.1, 0, NULL);
  double om[3] = {1, 0, PI / 2};
  rl_rod_set_omega_const(rod, om, NULL);
  return rod;
}

static rl_sim *bdf_sim(rl_rod **rods, size_t n, double mu, double rtol) {
  rl_sim_params p = {mu, 0.5, 0};
  p.method = RL_BDF;
  p.rtol = rtol;
  rl_sim *sim = rl_sim_new(&p, rods, n, &last_err);
  CHECK(sim != NULL, "bdf sim: %s", last_err.msg);
  return sim;
}

/* Run to exactly t_end through the run loop. */
static int run_to(rl_sim *sim, double t_end) {
  rl_run_opts o;
  rl_run_opts_init(&o);
  o.t_end = t_end;
  rl_run_result r;
  int rc = rl_run(sim, &o, &r, &last_err);
  CHECK(rc == RL_OK && strcmp(r.reason, "t_end") == 0, "run to %g: %s", t_end, last_err.msg);
  return rc;
}

/* Forward Euler positions of rod (made by mk) at t_end with step dt. */
static void euler_positions(rl_rod *(*mk)(void), double mu, double dt, double t_end,
                            double *x) {
  rl_rod *rod = mk();
  rl_sim_params p = {mu, 0.5, dt};
  rl_sim *sim = rl_sim_new(&p, &rod, 1, NULL);
  CHECK(rl_sim_step(sim, lround(t_end / dt), &last_err) == RL_OK, "euler: %s", last_err.msg);
  memcpy(x, rl_rod_positions(rod), 3 * rl_rod_n(rod) * sizeof(double));
  rl_sim_free(sim);
  rl_rod_free(rod);
}

/* Reference: Richardson extrapolation of Euler at dt and dt/2 (first order). */
static void richardson(rl_rod *(*mk)(void), double mu, double dt, double t_end, size_t n,
                       double *ref) {
  double *a = malloc(3 * n * sizeof(double)), *b = malloc(3 * n * sizeof(double));
  euler_positions(mk, mu, dt, t_end, a);
  euler_positions(mk, mu, dt / 2, t_end, b);
  for (size_t j = 0; j < 3 * n; j++) ref[j] = 2 * b[j] - a[j];
  free(a);
  free(b);
}

static double max_diff(const double *a, const double *b, size_t len) {
  double d = 0;
  for (size_t j = 0; j < len; j++) d = fmax(d, fabs(a[j] - b[j]));
  return d;
}

/* Largest |D_i . D_j - delta_ij| and |D1 x D2 - D3| over all frames. */
static double frame_error(const rl_rod *rod) {
  const double *d = rl_rod_frames(rod);
  double e = 0;
  for (size_t k = 0; k < rl_rod_n(rod); k++) {
    const double *f = d + 9 * k;
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) {
        double dot = f[3 * i] * f[3 * j] + f[3 * i + 1] * f[3 * j + 1] + f[3 * i + 2] * f[3 * j + 2];
        e = fmax(e, fabs(dot - (i == j)));
      }
    double c[3] = {f[1] * f[5] - f[2] * f[4], f[2] * f[3] - f[0] * f[5], f[0] * f[4] - f[1] * f[3]};
    for (int i = 0; i < 3; i++) e = fmax(e, fabs(c[i] - f[6 + i]));
  }
  return e;
}

/* Table 4.3 standard case at t = 2e-4 s: bdf at rtol = 1e-8 agrees with
   Richardson-extrapolated Euler (dt = 5e-8, 2.5e-8) to 1e-6 L, and the
   error of bdf falls with rtol (the table of docs/PERFORMANCE.md). */
static void test_convergence(void) {
  const double t_end = 2e-4, L = 9.9;
  double ref[300], e_euler[300];
  richardson(standard_rod, 8.9e-8, 5e-8, t_end, 100, ref);
  euler_positions(standard_rod, 8.9e-8, 1e-7, t_end, e_euler);
  printf("Table 4.3 case at t = 2e-4 s, max |X - X_ref| / L (reference: Richardson, Euler "
         "dt = 5e-8, 2.5e-8)\n  euler dt = 1e-7: %.3g (2000 flow evaluations)\n",
         max_diff(e_euler, ref, 300) / L);
  const double rtols[4] = {1e-4, 1e-6, 1e-8, 1e-10};
  double err[4];
  for (int i = 0; i < 4; i++) {
    rl_rod *rod = standard_rod();
    rl_sim *sim = bdf_sim(&rod, 1, 8.9e-8, rtols[i]);
    run_to(sim, t_end);
    err[i] = max_diff(rl_rod_positions(rod), ref, 300) / L;
    rl_sim_stats st = rl_sim_stats_get(sim);
    printf("  bdf rtol = %g: %.3g (%ld steps, %ld flow evaluations, %ld GMRES iterations)\n",
           rtols[i], err[i], st.steps, st.flow_evaluations, st.linear_iterations);
    CHECK(frame_error(rod) < 1e-12, "frames orthonormal: %g", frame_error(rod));
    rl_sim_free(sim);
    rl_rod_free(rod);
  }
  CHECK(err[2] < 1e-6, "bdf at rtol 1e-8 against the reference: %g L", err[2]);
  CHECK(err[0] > err[1] && err[1] > err[2], "the error falls with rtol: %g %g %g", err[0],
        err[1], err[2]);
  CHECK(err[0] < 1e-4, "even rtol 1e-4 is within 1e-4 L: %g", err[0]);
}

/* A log of the records a run writes. */
typedef struct log_sink {
  double t[64], xlast[64][3]; /* the time and rod 1's last node at each record */
  long steps[64];
  int nrec, finished;
  char why[256];
} log_sink;

static int log_record(void *ctx, rl_sim *sim, rl_err *err) {
  log_sink *l = ctx;
  if (l->nrec < 64) {
    const rl_rod *rod = rl_sim_rod(sim, 0);
    memcpy(l->xlast[l->nrec], rl_rod_positions(rod) + 3 * (rl_rod_n(rod) - 1), 3 * sizeof(double));
    l->t[l->nrec] = rl_sim_time(sim);
    l->steps[l->nrec] = rl_sim_steps(sim);
  }
  l->nrec++;
  return RL_OK;
}

static int log_finish(void *ctx, rl_sim *sim, const char *why, rl_err *err) {
  log_sink *l = ctx;
  l->finished++;
  snprintf(l->why, sizeof l->why, "%s", why ? why : "(null)");
  return RL_OK;
}

/* The run loop with bdf: t_end exactly, records at multiples of every_t
   from the interpolant (and the state there is the interpolated one, not
   the step's), a record every N steps, the energy crossing located inside
   a step. */
static void test_run_loop(void) {
  rl_rod *rod = standard_rod();
  rl_sim *sim = bdf_sim(&rod, 1, 8.9e-8, 1e-6);
  log_sink l = {.nrec = 0};
  rl_sink sink = {&l, log_record, log_finish};
  rl_run_opts o;
  rl_run_result r;
  rl_run_opts_init(&o);
  o.t_end = 1.234567e-5;
  o.sink = &sink;
  o.every_t = 2e-6;
  CHECK(rl_run(sim, &o, &r, &last_err) == RL_OK && strcmp(r.reason, "t_end") == 0, "%s",
        last_err.msg);
  CHECK(rl_sim_time(sim) == 1.234567e-5, "t_end hit exactly: %.17g", rl_sim_time(sim));
  CHECK(l.nrec == 8 && l.t[0] == 0 && l.t[7] == 1.234567e-5, "start, 6 of every_t, end: %d",
        l.nrec);
  for (int k = 1; k <= 6 && k < l.nrec; k++)
    CHECK(l.t[k] == k * 2e-6, "record %d at %.17g", k, l.t[k]);
  CHECK(l.steps[6] > 5, "more than one record per step is not needed: %ld steps", l.steps[6]);
  /* an interpolated record against a run that stops exactly there */
  rl_rod *r2 = standard_rod();
  rl_sim *s2 = bdf_sim(&r2, 1, 8.9e-8, 1e-8);
  run_to(s2, 8e-6);
  double d = max_diff(l.xlast[4], rl_rod_positions(r2) + 297, 3);
  CHECK(d < 1e-6, "record at 8e-6 against a run to 8e-6: %g um", d);
  double t0, t1;
  rl_sim_show_span(sim, &t0, &t1);
  CHECK(t0 < t1 && t1 == rl_sim_time(sim), "the last step's span [%g, %g]", t0, t1);
  CHECK(rl_sim_show(sim, t0 - 1e-9, &last_err) == RL_EINVAL, "outside the span refused");
  rl_sim_free(s2);
  rl_rod_free(r2);

  /* a step that passes several multiples of every_t and ends on one (t_end;
     powers of two: exact multiples): each multiple recorded once, at its
     time, the one at the end with the end state */
  rl_run_opts_init(&o);
  o.every_t = ldexp(1, -22); /* 2.4e-7 s, shorter than the solver's steps here */
  CHECK(run_to(sim, 100 * o.every_t) == RL_OK, "%s", last_err.msg);
  memset(&l, 0, sizeof l);
  o.t_end = 104 * o.every_t;
  o.sink = &sink;
  CHECK(rl_run(sim, &o, &r, &last_err) == RL_OK, "%s", last_err.msg);
  CHECK(r.steps < 4 && l.nrec == 5, "fewer steps than multiples, 5 records: %ld, %d", r.steps,
        l.nrec);
  for (int k = 0; k < l.nrec && k < 64; k++)
    CHECK(l.t[k] == (100 + k) * o.every_t, "record %d at %.17g", k, l.t[k]);
  CHECK(l.nrec > 1 && max_diff(l.xlast[l.nrec - 1], rl_rod_positions(rod) + 297, 3) == 0,
        "the last record is the end state");

  /* every N steps */
  memset(&l, 0, sizeof l);
  rl_run_opts_init(&o);
  o.steps = 10;
  o.sink = &sink;
  o.every = 4;
  long s0 = rl_sim_steps(sim);
  CHECK(rl_run(sim, &o, &r, &last_err) == RL_OK && r.steps == 10, "steps");
  CHECK(l.nrec >= 3 && l.steps[0] == s0 && l.steps[l.nrec - 1] == s0 + 10, "records %d", l.nrec);
  for (int k = 1; k + 1 < l.nrec; k++) CHECK(l.steps[k] % 4 == 0, "record at step %ld", l.steps[k]);
  rl_sim_free(sim);
  rl_rod_free(rod);
}

/* energy_below: the crossing located by root finding, not at a step: E
   there is the threshold to the solver's tolerance, and the time lies
   between Euler's last state above and first state below (steps 5404,
   5405 of dt = 1e-7, docs/model.md M23). */
static void test_energy_root(void) {
  rl_rod *rod = standard_rod();
  rl_sim *sim = bdf_sim(&rod, 1, 8.9e-8, 1e-8);
  rl_run_opts o;
  rl_run_result r;
  rl_run_opts_init(&o);
  o.energy_stop = 1;
  o.energy_below = 1e-2;
  o.t_end = 1e-3;
  CHECK(rl_run(sim, &o, &r, &last_err) == RL_OK && strcmp(r.reason, "energy_below") == 0,
        "reason %s: %s", r.reason ? r.reason : "-", last_err.msg);
  rl_energy e;
  rl_sim_energy(sim, &e, NULL, NULL);
  double t = rl_sim_time(sim);
  printf("energy_below 1e-2: bdf (rtol 1e-8) t = %.9g s, E = %.12g; Euler between 5.404e-4 and "
         "5.405e-4\n", t, e.total);
  CHECK(fabs(e.total - 1e-2) < 1e-8, "E at the root %.12g", e.total);
  CHECK(t > 5.404e-4 && t <= 5.405e-4, "crossing time %.9g", t);
  CHECK(rl_sim_stats_get(sim).steps < 1000, "far fewer steps than Euler's 5405: %ld",
        rl_sim_stats_get(sim).steps);
  /* it goes on from there */
  CHECK(rl_sim_step(sim, 3, &last_err) == RL_OK && rl_sim_time(sim) > t, "%s", last_err.msg);
  rl_sim_energy(sim, &e, NULL, NULL);
  CHECK(e.total < 1e-2, "below after the crossing: %g", e.total);
  rl_sim_free(sim);
  rl_rod_free(rod);
}

/* A point tether S = 50 at mu = 8.9e-8: dt S/(4 pi mu eps) = 8.9 at the
   thesis' dt, unstable for Euler; bdf runs it (the thesis' Case 3 under
   reading (a) at mu = 8.9e-8), with a second rod in the same flow. The
   energy of this gradient flow falls. */
static void test_tether_and_two_rods(void) {
  rl_rod *a = rl_rod_new_straight(150, 0.1, 0, NULL), *b = rl_rod_new_straight(20, 0.1, 0, NULL);
  double om[3] = {4.4, 0, 5.7188}, anchor[3] = {0, 0, 0};
  rl_rod_set_omega_const(a, om, NULL);
  rl_rod_add_tether(a, 0, 50, anchor, NULL);
  double *xb = rl_rod_positions_mut(b);
  for (int k = 0; k < 20; k++) xb[3 * k] += 3.0;
  rl_rod *both[2] = {a, b};
  rl_sim *sim = bdf_sim(both, 2, 8.9e-8, 1e-5);
  rl_energy e0, e1;
  rl_sim_energy(sim, &e0, NULL, NULL);
  CHECK(run_to(sim, 5e-5) == RL_OK, "tether S = 50 runs");
  rl_sim_energy(sim, &e1, NULL, NULL);
  CHECK(e1.total < e0.total && isfinite(e1.total), "energy falls %g -> %g", e0.total, e1.total);
  CHECK(frame_error(a) < 1e-12 && frame_error(b) < 1e-12, "frames");
  double moved = fabs(rl_rod_positions(b)[0] - 3.0) + fabs(rl_rod_positions(b)[1]);
  CHECK(moved > 0, "the free rod moves in the other's flow");
  rl_sim_stats st = rl_sim_stats_get(sim);
  CHECK(st.jacobians >= 1 && st.linear_iterations > 0 && st.flow_evaluations > st.steps,
        "stats %ld %ld %ld", st.jacobians, st.linear_iterations, st.flow_evaluations);
  rl_sim_free(sim);
  rl_rod_free(a);
  rl_rod_free(b);
}

/* The Sim 1 wave (kappa 0.1, tau 0.3, sigma 2e4), C-native and as a
   function: bdf agrees with Richardson Euler, and the function with the
   wave bit for bit. */
static const rl_wave sim1 = {0.1, 0.1, 0.3, 2e4};

static rl_rod *wave_rod(void) {
  rl_rod *rod = rl_rod_new_straight(100, 0.1, 0, NULL);
  rl_rod_set_omega_wave(rod, &sim1, NULL);
  return rod;
}

static int wave_fn(void *ctx, size_t n, const double *s, double t, double *om, rl_err *err) {
  for (size_t i = 0; i < n; i++) rl_wave_omega(&sim1, s[i], t, om + 3 * i);
  return RL_OK;
}

static void test_waves(void) {
  const double t_end = 1e-4;
  double ref[300];
  richardson(wave_rod, 8.9e-8, 5e-8, t_end, 100, ref);
  rl_rod *rw = wave_rod(), *rf = rl_rod_new_straight(100, 0.1, 0, NULL);
  rl_rod_set_omega_fn(rf, wave_fn, NULL);
  rl_sim *sw = bdf_sim(&rw, 1, 8.9e-8, 1e-8), *sf = bdf_sim(&rf, 1, 8.9e-8, 1e-8);
  run_to(sw, t_end);
  run_to(sf, t_end);
  double e = max_diff(rl_rod_positions(rw), ref, 300) / 9.9;
  CHECK(e < 1e-6, "wave: bdf against Richardson Euler %g L", e);
  CHECK(memcmp(rl_rod_positions(rw), rl_rod_positions(rf), 300 * sizeof(double)) == 0,
        "a function Omega gives the wave's run bit for bit");
  rl_sim_free(sw);
  rl_sim_free(sf);
  rl_rod_free(rw);
  rl_rod_free(rf);
}

/* Ctrl-C, a failing Omega, bad parameters, stats of both methods. */
static void test_errors_and_stats(void) {
  rl_rod *rod = standard_rod();
  rl_sim *sim = bdf_sim(&rod, 1, 8.9e-8, 1e-6);
  static volatile sig_atomic_t flag = 1;
  rl_sim_set_interrupt(sim, &flag);
  CHECK(rl_sim_step(sim, 10, &last_err) == RL_EINTERRUPT && flag == 0 &&
        rl_sim_steps(sim) == 0, "interrupt honoured before the first step");
  CHECK(rl_sim_step(sim, 10, &last_err) == RL_OK && rl_sim_steps(sim) == 10, "goes on");
  rl_sim_free(sim);
  failing_omega_ctx calls = {0, 20};
  rl_rod_set_omega_fn(rod, failing_omega, &calls);
  sim = bdf_sim(&rod, 1, 8.9e-8, 1e-6);
  int rc = rl_sim_step(sim, 100, &last_err);
  CHECK(rc == RL_ECALLBACK && strstr(last_err.msg, "no Omega after 20 calls") &&
        strstr(last_err.msg, "Omega(s,t) of rod 1 failed"), "callback failure: %d %s", rc,
        last_err.msg);
  CHECK(frame_error(rod) < 1e-12, "the last good state is left");
  rl_sim_free(sim);

  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  p.method = RL_BDF;
  CHECK(!rl_sim_new(&p, &rod, 1, &last_err) && strstr(last_err.msg, "'dt'"), "%s", last_err.msg);
  p.dt = 0;
  p.rtol = -1;
  CHECK(!rl_sim_new(&p, &rod, 1, &last_err) && strstr(last_err.msg, "'rtol'"), "%s", last_err.msg);
  p.rtol = 1e-6;
  p.atol = NAN;
  CHECK(!rl_sim_new(&p, &rod, 1, &last_err) && strstr(last_err.msg, "'atol'"), "%s", last_err.msg);
  p.atol = 0;
  p.dt_max = -1;
  CHECK(!rl_sim_new(&p, &rod, 1, &last_err) && strstr(last_err.msg, "'dt_max'"), "%s",
        last_err.msg);
  p.dt_max = 1e-6;
  sim = rl_sim_new(&p, &rod, 1, &last_err);
  double om[3] = {1, 0, PI / 2};
  rl_rod_set_omega_const(rod, om, NULL);
  CHECK(sim && rl_sim_params_get(sim).rtol == 1e-6, "defaults");
  run_to(sim, 2e-5);
  CHECK(rl_sim_steps(sim) >= 20, "dt_max bounds the step: %ld steps", rl_sim_steps(sim));
  rl_sim_free(sim);

  rl_sim_params pe = {8.9e-8, 0.5, 1e-7};
  sim = rl_sim_new(&pe, &rod, 1, NULL);
  rl_sim_step(sim, 7, NULL);
  rl_sim_stats st = rl_sim_stats_get(sim);
  CHECK(st.steps == 7 && st.flow_evaluations == 7 && st.jacobians == 0 &&
        st.linear_iterations == 0 && st.rejected == 0, "euler stats");
  CHECK(rl_sim_show(sim, rl_sim_time(sim) / 2, &last_err) == RL_EINVAL, "euler: no dense output");
  rl_sim_free(sim);
  rl_rod_free(rod);
}

/* Bit-identical for 1 and 2 threads; a shown state does not change the
   trajectory. */
static void test_determinism(void) {
  rl_rod *a = standard_rod(), *b = standard_rod();
  rl_sim *sa = bdf_sim(&a, 1, 8.9e-8, 1e-6), *sb = bdf_sim(&b, 1, 8.9e-8, 1e-6);
  rl_sim_set_threads(sb, 2, NULL);
  rl_sim_step(sa, 30, NULL);
  rl_sim_step(sb, 15, NULL);
  double t0, t1;
  rl_sim_show_span(sb, &t0, &t1);
  CHECK(rl_sim_show(sb, 0.5 * (t0 + t1), &last_err) == RL_OK, "%s", last_err.msg);
  rl_sim_step(sb, 15, NULL);
  CHECK(rl_sim_time(sa) == rl_sim_time(sb) &&
        memcmp(rl_rod_positions(a), rl_rod_positions(b), 300 * sizeof(double)) == 0 &&
        memcmp(rl_rod_frames(a), rl_rod_frames(b), 900 * sizeof(double)) == 0,
        "bit-identical (threads, a shown state between)");
  rl_sim_free(sa);
  rl_sim_free(sb);
  rl_rod_free(a);
  rl_rod_free(b);
}

/* Whether every position and frame entry of rod is finite. */
static int rod_is_finite(const rl_rod *rod) {
  for (size_t k = 0; k < 3 * rl_rod_n(rod); k++)
    if (!isfinite(rl_rod_positions(rod)[k])) return 0;
  for (size_t k = 0; k < 9 * rl_rod_n(rod); k++)
    if (!isfinite(rl_rod_frames(rod)[k])) return 0;
  return 1;
}

/* A step the solver cannot take (dt_max = 1e-310, below what it resolves)
   fails and leaves the last accepted state: finite, at the last time. */
static void test_failed_step_keeps_state(void) {
  rl_rod *rod = rl_rod_new_straight(10, 0.1, 0, NULL);
  rl_rod_set_omega_const(rod, (double[3]){1, 0, PI / 2}, NULL);
  rl_sim_params p = {8.9e-8, 0.5, 0};
  p.method = RL_BDF;
  p.dt_max = 1e-310;
  rl_sim *sim = rl_sim_new(&p, &rod, 1, NULL);
  double x0[30];
  memcpy(x0, rl_rod_positions(rod), sizeof x0);
  int rc = RL_OK;
  for (int i = 0; i < 5 && rc == RL_OK; i++) {
    rc = rl_sim_step(sim, 1, &last_err);
    CHECK(rod_is_finite(rod), "step %d (rc %d): the state stays finite", i + 1, rc);
  }
  CHECK(rc == RL_EUNSTABLE && strstr(last_err.msg, "'dt_max' = 1e-310 s is too small"),
        "the solver fails, naming dt_max: rc %d, %s", rc, last_err.msg);
  CHECK(memcmp(x0, rl_rod_positions(rod), sizeof x0) == 0, "the last accepted state is the start");
  rl_energy e;
  CHECK(rl_sim_energy(sim, &e, NULL, NULL) == RL_OK && isfinite(e.total), "its energy is finite");
  rl_sim_free(sim);
  rl_rod_free(rod);
}

/* rtol = 1e-300 asks more than doubles resolve: said as such, naming the
   tolerances, not diagnosed as a blow-up ("tighten 'rtol'"). */
static void test_too_much_accuracy(void) {
  rl_rod *rod = rl_rod_new_straight(10, 0.1, 0, NULL);
  rl_rod_set_omega_const(rod, (double[3]){1, 0, PI / 2}, NULL);
  rl_sim_params p = {8.9e-8, 0.5, 0};
  p.method = RL_BDF;
  p.rtol = 1e-300;
  rl_sim *sim = rl_sim_new(&p, &rod, 1, NULL);
  int rc = rl_sim_step(sim, 5, &last_err);
  CHECK(rc != RL_OK && strstr(last_err.msg, "too much accuracy") &&
        strstr(last_err.msg, "'rtol' = 1e-300") && strstr(last_err.msg, "'atol'") &&
        !strstr(last_err.msg, "tighten"), "rc %d: %s", rc, last_err.msg);
  CHECK(rod_is_finite(rod) && rl_sim_steps(sim) == 0, "the state is the start's");
  rl_sim_free(sim);
  rl_rod_free(rod);
}

/* linsol = "banded" (M37) solves the same Newton systems by another
   preconditioner: the trajectory is gmres' to the tolerance, at a few
   times, and it counts its Newton iterations and model evaluations. */
static void test_banded_same_trajectory(void) {
  rl_rod *rods[2] = {standard_rod(), standard_rod()};
  rl_sim *sims[2];
  for (int i = 0; i < 2; i++) {
    rl_sim_params p = {8.9e-8, 0.5, 0};
    p.method = RL_BDF;
    p.rtol = 1e-6;
    p.linsol = i ? RL_LINSOL_BANDED : RL_LINSOL_GMRES;
    sims[i] = rl_sim_new(&p, &rods[i], 1, &last_err);
    CHECK(sims[i] != NULL, "sim: %s", last_err.msg);
  }
  for (int k = 1; k <= 3; k++) {
    for (int i = 0; i < 2; i++) run_to(sims[i], 1e-4 * k);
    double d = max_diff(rl_rod_positions(rods[0]), rl_rod_positions(rods[1]), 300) / 9.9;
    CHECK(d < 1e-5, "banded off gmres by %g L at t = %g", d, 1e-4 * k);
  }
  rl_sim_stats st = rl_sim_stats_get(sims[1]);
  CHECK(st.newton_iterations >= st.steps && st.local_evaluations > st.jacobians &&
        st.jacobians > 0, "banded stats: %ld newton, %ld setups, %ld model evaluations",
        st.newton_iterations, st.jacobians, st.local_evaluations);
  for (int i = 0; i < 2; i++) {
    rl_sim_free(sims[i]);
    rl_rod_free(rods[i]);
  }
}

int main(void) {
  test_failed_step_keeps_state();
  test_too_much_accuracy();
  test_convergence();
  test_run_loop();
  test_energy_root();
  test_tether_and_two_rods();
  test_waves();
  test_errors_and_stats();
  test_determinism();
  test_banded_same_trajectory();
  return check_report("test_bdf");
}
