/* Fixtures shared by the C tests: a rod far from any symmetry and an Omega
   that fails. Header-only, so a test includes what it uses. */
#ifndef RL_FIXTURES_H
#define RL_FIXTURES_H

#include <stdlib.h>
#include <string.h>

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

/* The rod's total energy at time t. */
static inline double energy_of(rl_rod *rod, double t) {
  rl_energy e;
  size_t n = rl_rod_n(rod);
  double *gm = malloc(6 * n * sizeof *gm);
  rl_rod_forces(rod, t, gm, gm + 3 * n, &e, NULL);
  free(gm);
  return e.total;
}

/* The state moved by h along (dX, dth): X + h dX, each frame turned by the
   world rotation h dth (as M20 turns it). */
static inline void displace(rl_rod *rod, const double *x0, const double *d0, const double *dX,
                     const double *dth, double h) {
  size_t n = rl_rod_n(rod);
  double *x = rl_rod_positions_mut(rod), *d = rl_rod_frames_mut(rod);
  memcpy(x, x0, 3 * n * sizeof *x);
  memcpy(d, d0, 9 * n * sizeof *d);
  for (size_t k = 0; k < n; k++) {
    for (int c = 0; c < 3; c++) x[3 * k + c] += h * dX[3 * k + c];
    rl_frame_rotate(d + 9 * k, dth + 3 * k, h);
  }
}

/* dE/dh at h = 0 along (dX, dth): central differences at h and h/2,
   Richardson-extrapolated (error O(h^4) plus round-off). */
static inline double directional(rl_rod *rod, const double *x0, const double *d0, const double *dX,
                          const double *dth, double h) {
  double D[2];
  for (int i = 0; i < 2; i++) {
    double hh = i ? h / 2 : h, ep, em;
    displace(rod, x0, d0, dX, dth, hh);
    ep = energy_of(rod, 0);
    displace(rod, x0, d0, dX, dth, -hh);
    em = energy_of(rod, 0);
    D[i] = (ep - em) / (2 * hh);
  }
  displace(rod, x0, d0, dX, dth, 0);
  return (4 * D[1] - D[0]) / 3;
}

#endif
