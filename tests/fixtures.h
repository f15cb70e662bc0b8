/* Fixtures shared by the C tests: a rod far from any symmetry and an Omega
   that fails. Header-only, so a test includes what it uses. */
#ifndef RL_FIXTURES_H
#define RL_FIXTURES_H

#include "check.h"
#include "rod/rod.h"
#include "util/err.h"

/* A bent, twisted, sheared rod far from any symmetry: the Eq. 4.10 helix
   (radius 0.5, rise 2.5) with noise of 0.1 ds on positions and of angle
   0.05 on frames (check_uniform), unequal moduli, a tether at node 0. */
static inline rl_rod *messy_rod(size_t n, double ds) {
  rl_rod *rod = rl_rod_new_helix(n, ds, 0.5, 2.5, NULL);
  double *x = rl_rod_positions_mut(rod), *d = rl_rod_frames_mut(rod);
  for (size_t k = 0; k < n; k++) {
    for (int c = 0; c < 3; c++) x[3 * k + c] += 0.1 * ds * check_uniform();
    double w[3] = {check_uniform(), check_uniform(), check_uniform()};
    rl_frame_rotate(d + 9 * k, w, 0.05);
  }
  rl_moduli mod = {{3.5e-3, 4.5e-3, 2.5e-3}, {0.8, 0.6, 1.1}};
  rl_rod_set_moduli(rod, &mod, NULL);
  double om[3] = {1, 0.3, 3.14159265358979323846 / 2};
  rl_rod_set_omega_const(rod, om, NULL);
  double anchor[3] = {0.05, -0.02, 0.01};
  rl_rod_add_tether(rod, 0, 5.0, anchor, NULL);
  return rod;
}

/* An Omega(s,t) callback (rl_rod_set_omega_fn) that gives zero `good`
   times and then fails with "no Omega after <good> calls". */
typedef struct failing_omega_ctx {
  int calls, good;
} failing_omega_ctx;

static inline int failing_omega(void *ctx, size_t n, const double *s, double t, double *om,
                                rl_err *err) {
  failing_omega_ctx *c = ctx;
  for (size_t i = 0; i < 3 * n; i++) om[i] = 0;
  return ++c->calls > c->good ? rl_err_set(err, RL_ECALLBACK, "no Omega after %d calls", c->good)
                              : RL_OK;
}

#endif
