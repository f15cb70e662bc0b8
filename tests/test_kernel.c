/*
** The regularized kernels against their analytic identities (docs/model.md,
** "Regularized kernels"): eps -> 0 limits, omega = 1/2 curl u, div u = 0,
** D1 + r^2 D2 = 2Q, source/target symmetry and the self term.
*/
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "kernel/stokes.h"

#define PI 3.14159265358979323846

static void test_identity_d1_d2_q(void) {
  for (double eps = 0.05; eps < 2; eps *= 3)
    for (double r = 0; r < 5; r += 0.37) {
      rl_kernel k;
      rl_kernel_eval(r * r, eps, &k);
      CHECK_CLOSE((k.d1 + r * r * k.d2) / (2 * k.q), 1.0, 1e-13);
    }
}

static void test_self_term(void) {
  double eps = 0.5;
  rl_kernel k;
  rl_kernel_eval(0, eps, &k);
  CHECK_CLOSE(k.h1, 1 / (4 * PI * eps), 1e-15);
  CHECK_CLOSE(0.25 * k.d1, 5 / (16 * PI * eps * eps * eps), 1e-15);
}

/* eps -> 0: Stokeslet, rotlet, and the dipole omega of docs/model.md M17. */
static void test_singular_limits(void) {
  double mu = 0.7, eps = 1e-4;
  double X[3] = {0.1, -0.2, 0.3}, x[3] = {0.9, 0.4, -0.5};
  double g[3] = {0.3, -1.1, 0.7}, m[3] = {-0.4, 0.2, 0.9}, zero[3] = {0, 0, 0};
  double r[3] = {x[0] - X[0], x[1] - X[1], x[2] - X[2]};
  double rn = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]), r3 = rn * rn * rn;
  double gr = g[0] * r[0] + g[1] * r[1] + g[2] * r[2];
  double mr = m[0] * r[0] + m[1] * r[1] + m[2] * r[2];
  double mxr[3] = {m[1] * r[2] - m[2] * r[1], m[2] * r[0] - m[0] * r[2], m[0] * r[1] - m[1] * r[0]};
  double gxr[3] = {g[1] * r[2] - g[2] * r[1], g[2] * r[0] - g[0] * r[2], g[0] * r[1] - g[1] * r[0]};
  double u[3], w[3];
  rl_stokes_at(x, 1, X, g, zero, eps, mu, u, w);
  for (int c = 0; c < 3; c++) {
    double stokeslet = (g[c] / rn + gr * r[c] / r3) / (8 * PI * mu);
    double rot = gxr[c] / (8 * PI * mu * r3); /* half the curl of the Stokeslet */
    CHECK(fabs(u[c] - stokeslet) < 1e-6 * fabs(stokeslet) + 1e-12, "stokeslet c=%d %g %g", c, u[c], stokeslet);
    CHECK(fabs(w[c] - rot) < 1e-6 * fabs(rot) + 1e-12, "rotlet of g c=%d %g %g", c, w[c], rot);
  }
  rl_stokes_at(x, 1, X, zero, m, eps, mu, u, w);
  for (int c = 0; c < 3; c++) {
    double rotlet = mxr[c] / (8 * PI * mu * r3);
    double dip = (-m[c] / r3 + 3 * mr * r[c] / (r3 * rn * rn)) / (16 * PI * mu);
    CHECK(fabs(u[c] - rotlet) < 1e-6 * fabs(rotlet) + 1e-12, "rotlet c=%d %g %g", c, u[c], rotlet);
    CHECK(fabs(w[c] - dip) < 1e-6 * fabs(dip) + 1e-12, "dipole c=%d %g %g", c, w[c], dip);
  }
}

/* omega = 1/2 curl u and div u = 0, by central differences of the field of
   several random Stokeslets and rotlets, at points near and inside the blobs. */
static void test_curl_and_div(void) {
  enum { NS = 4 };
  double X[3 * NS], g[3 * NS], m[3 * NS];
  for (int i = 0; i < 3 * NS; i++) {
    X[i] = check_uniform();
    g[i] = check_uniform();
    m[i] = check_uniform();
  }
  double mu = 8.9e-2, eps = 0.5, h = 1e-5;
  for (int trial = 0; trial < 20; trial++) {
    double x[3] = {1.5 * check_uniform(), 1.5 * check_uniform(), 1.5 * check_uniform()};
    double J[3][3]; /* J[a][b] = du_a/dx_b */
    for (int b = 0; b < 3; b++) {
      double xp[3], xm[3], up[3], um[3], w[3];
      memcpy(xp, x, sizeof xp);
      memcpy(xm, x, sizeof xm);
      xp[b] += h;
      xm[b] -= h;
      rl_stokes_at(xp, NS, X, g, m, eps, mu, up, w);
      rl_stokes_at(xm, NS, X, g, m, eps, mu, um, w);
      for (int a = 0; a < 3; a++) J[a][b] = (up[a] - um[a]) / (2 * h);
    }
    double u[3], w[3];
    rl_stokes_at(x, NS, X, g, m, eps, mu, u, w);
    double curl[3] = {J[2][1] - J[1][2], J[0][2] - J[2][0], J[1][0] - J[0][1]};
    double scale = fabs(J[0][0]) + fabs(J[1][1]) + fabs(J[2][2]) + fabs(curl[0]) +
                   fabs(curl[1]) + fabs(curl[2]);
    for (int c = 0; c < 3; c++)
      CHECK(fabs(w[c] - 0.5 * curl[c]) < 1e-7 * scale, "trial %d c=%d w=%.12g curl/2=%.12g",
            trial, c, w[c], 0.5 * curl[c]);
    double div = J[0][0] + J[1][1] + J[2][2];
    CHECK(fabs(div) < 1e-7 * scale, "trial %d div u = %g (scale %g)", trial, div, scale);
  }
}

/* Swapping source and target: the g -> u and m -> omega parts are even in
   r, the m -> u and g -> omega parts odd. */
static void test_swap_symmetry(void) {
  double x[6] = {0.1, 0.2, -0.3, 0.8, -0.5, 0.4};
  double v[3] = {0.3, -0.7, 1.2}, zero[3] = {0, 0, 0};
  double eps = 0.5, mu = 8.9e-8;
  double g[6], m[6], u[6], w[6];
  double ua[6], wa[6];
  /* force on node 1 only, then on node 2 only */
  memcpy(g, v, sizeof v), memcpy(g + 3, zero, sizeof zero), memset(m, 0, sizeof m);
  rl_stokes_reference(2, x, g, m, eps, mu, ua, wa);
  memcpy(g, zero, sizeof zero), memcpy(g + 3, v, sizeof v);
  rl_stokes_reference(2, x, g, m, eps, mu, u, w);
  for (int c = 0; c < 3; c++) {
    CHECK_CLOSE(u[c], ua[3 + c], 1e-14);
    CHECK_CLOSE(w[c] / wa[3 + c], -1.0, 1e-14);
  }
  memset(g, 0, sizeof g), memcpy(m, v, sizeof v), memcpy(m + 3, zero, sizeof zero);
  rl_stokes_reference(2, x, g, m, eps, mu, ua, wa);
  memcpy(m, zero, sizeof zero), memcpy(m + 3, v, sizeof v);
  rl_stokes_reference(2, x, g, m, eps, mu, u, w);
  for (int c = 0; c < 3; c++) {
    CHECK_CLOSE(u[c] / ua[3 + c], -1.0, 1e-14);
    CHECK_CLOSE(w[c], wa[3 + c], 1e-14);
  }
}

int main(void) {
  check_seed(12345);
  test_identity_d1_d2_q();
  test_self_term();
  test_singular_limits();
  test_curl_and_div();
  test_swap_symmetry();
  return check_report("test_kernel");
}
