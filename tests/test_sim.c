/*
** Time stepping (model.md "Time step", "Stability of forward Euler") and the
** thesis Table 4.3 standard case.
*/
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "kernel/stokes.h"
#include "step/sim.h"

#define PI 3.14159265358979323846

/* A stretched two-node rod, by hand: g1 = b3 delta e3 = -g2, no torque, so
   after one step X1 = dt u1 with mu u1 = g1 (H1(0) - H1(L) - L^2 H2(L)). */
static void test_two_nodes_by_hand(void) {
  double delta = 0.05, ds = 0.1, L = ds * (1 + delta), b3 = 0.8, mu = 8.9e-8, eps = 0.5, dt = 1e-7;
  double x[6] = {0, 0, 0, 0, 0, L}, d[18] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  rl_rod *rod = rl_rod_new_points(2, ds, x, d);
  rl_sim_params p = {mu, eps, dt};
  rl_sim *sim = rl_sim_new(&p, &rod, 1);
  rl_energy e;
  rl_sim_energy(sim, &e, NULL);
  CHECK_CLOSE(e.stretch, 0.5 * b3 * delta * delta * ds, 1e-12);
  CHECK(e.bend == 0 && e.twist == 0 && e.shear == 0, "only stretch energy");
  rl_kernel k0, kL;
  rl_kernel_eval(0, eps, &k0);
  rl_kernel_eval(L * L, eps, &kL);
  double u1 = b3 * delta * (k0.h1 - kL.h1 - L * L * kL.h2) / mu;
  CHECK(rl_sim_step(sim, 1) == RL_OK, "one step");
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

/* Table 4.3 standard case: straight rod, Omega = (1, 0, pi/2), mu = 8.9e-8;
   the energy first drops to 1e-2 fJ after 5405 completed steps (the thesis
   prints iStep = 5406, see thesis-simulations.md). The energy never rises. */
static void test_table_4_3_standard(void) {
  rl_rod *rod = rl_rod_new_straight(100, 0.1, 0);
  double om[3] = {1, 0, PI / 2};
  rl_rod_set_omega_const(rod, om);
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, &rod, 1);
  rl_sim_set_threads(sim, 2);
  rl_energy e;
  double prev = INFINITY;
  int rises = 0;
  for (;;) {
    rl_sim_energy(sim, &e, NULL);
    if (e.total > prev) rises++;
    prev = e.total;
    if (e.total <= 1e-2 || rl_sim_steps(sim) > 20000) break;
    if (rl_sim_step(sim, 1) != RL_OK) break;
  }
  CHECK(rl_sim_steps(sim) == 5405, "completed steps %ld", rl_sim_steps(sim));
  CHECK(rises == 0, "energy rose %d times", rises);
  rl_sim_free(sim);
  rl_rod_free(rod);
}

/* A point tether S = 50 at mu = 8.9e-8: dt S/(4 pi mu eps) ~ 9 > 2. */
static void test_blowup_detected(void) {
  rl_rod *rod = rl_rod_new_straight(150, 0.1, 0);
  double om[3] = {4.4, 0, 5.7188}, anchor[3] = {0, 0, 0};
  rl_rod_set_omega_const(rod, om);
  rl_rod_add_tether(rod, 0, 50, anchor);
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, &rod, 1);
  int rc = rl_sim_step(sim, 5000);
  CHECK(rc == RL_EUNSTABLE, "rc %d", rc);
  CHECK(rl_sim_steps(sim) < 500, "stopped at step %ld", rl_sim_steps(sim));
  CHECK(strstr(rl_sim_error(sim), "tether") != NULL, "message: %s", rl_sim_error(sim));
  CHECK(strstr(rl_sim_error(sim), "step") != NULL, "message names the step");
  rl_energy e;
  rl_sim_energy(sim, &e, NULL);
  CHECK(isfinite(e.total), "the state left is the last finite one");
  rl_sim_free(sim);
  /* the same tether at mu = 8.9e-7 is stable */
  rl_rod *r2 = rl_rod_new_straight(150, 0.1, 0);
  rl_rod_set_omega_const(r2, om);
  rl_rod_add_tether(r2, 0, 50, anchor);
  rl_sim_params p2 = {8.9e-7, 0.5, 1e-7};
  sim = rl_sim_new(&p2, &r2, 1);
  CHECK(rl_sim_step(sim, 2000) == RL_OK, "mu = 8.9e-7 stays stable: %s", rl_sim_error(sim));
  rl_sim_free(sim);
  rl_rod_free(rod);
  rl_rod_free(r2);
}

/* Two rods in one flow: each feels the other, and the sum is symmetric. */
static void test_two_rods(void) {
  rl_rod *a = rl_rod_new_straight(20, 0.1, 0), *b = rl_rod_new_straight(20, 0.1, 0);
  double om[3] = {1, 0, PI / 2};
  rl_rod_set_omega_const(a, om);
  double *xb = rl_rod_positions_mut(b);
  for (int k = 0; k < 20; k++) xb[3 * k] += 1.0;
  rl_rod *both[2] = {a, b};
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, both, 2);
  CHECK(rl_sim_nodes(sim) == 40, "nodes %zu", rl_sim_nodes(sim));
  const double *u = rl_sim_velocities(sim);
  double ub = 0;
  for (int k = 20; k < 40; k++) ub = fmax(ub, fabs(u[3 * k]) + fabs(u[3 * k + 1]) + fabs(u[3 * k + 2]));
  CHECK(ub > 0, "the stress-free rod is moved by its neighbour's flow");
  rl_energy tot, per[2];
  rl_sim_energy(sim, &tot, per);
  CHECK(per[1].total < 1e-28 && tot.total == per[0].total + per[1].total, "energy split per rod");
  rl_rod *dup[2] = {a, a};
  CHECK(rl_sim_new(&p, dup, 2) == NULL, "a rod twice is refused");
  rl_sim_free(sim);
  rl_rod_free(a);
  rl_rod_free(b);
}

static void test_bad_params(void) {
  rl_rod *rod = rl_rod_new_straight(10, 0.1, 0);
  rl_sim_params bad[] = {{0, 0.5, 1e-7}, {8.9e-8, 0, 1e-7}, {8.9e-8, 0.5, 0}, {8.9e-8, 0.5, -1},
                         {NAN, 0.5, 1e-7}};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
    CHECK(rl_sim_new(&bad[i], &rod, 1) == NULL, "bad params %zu refused", i);
  rl_rod_free(rod);
}

static int failing_omega(void *ctx, size_t n, const double *s, double t, double *om) {
  int *calls = ctx;
  for (size_t i = 0; i < 3 * n; i++) om[i] = 0;
  return ++*calls > 3;
}

static void test_callback_failure(void) {
  rl_rod *rod = rl_rod_new_straight(10, 0.1, 0);
  int calls = 0;
  rl_rod_set_omega_fn(rod, failing_omega, &calls);
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, &rod, 1);
  int rc = rl_sim_step(sim, 10);
  CHECK(rc == RL_ECALLBACK, "rc %d", rc);
  CHECK(rl_sim_steps(sim) == 3, "three steps completed before the failure: %ld", rl_sim_steps(sim));
  rl_sim_free(sim);
  rl_rod_free(rod);
}

static void test_interrupt(void) {
  rl_rod *rod = rl_rod_new_straight(10, 0.1, 0);
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, &rod, 1);
  rl_interrupt = 1;
  CHECK(rl_sim_step(sim, 10) == RL_EINTERRUPT, "interrupt honoured");
  CHECK(rl_interrupt == 0 && rl_sim_steps(sim) == 0, "flag cleared, no step taken");
  CHECK(rl_sim_step(sim, 10) == RL_OK && rl_sim_steps(sim) == 10, "goes on after");
  rl_sim_free(sim);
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
  return check_report("test_sim");
}
