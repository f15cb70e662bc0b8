/*
** The regularized kernels against their analytic identities (docs/model.md,
** "Regularized kernels"): eps -> 0 limits, omega = 1/2 curl u, div u = 0,
** D1 + r^2 D2 = 2Q, source/target symmetry and the self term; the dense
** solve and eigenvalues (kernel/dense.h) on hand-checkable matrices, and the
** spectrum of two blobs' mobility (M48).
*/
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "kernel/dense.h"
#include "kernel/mobility.h"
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
  /* one blob's mobilities are the kernels' self terms over mu */
  const double mu = 8.9e-8;
  CHECK_CLOSE(rl_stokes_self_mobility(mu, eps) * mu / k.h1, 1.0, 1e-15);
  CHECK_CLOSE(rl_stokes_self_rotational_mobility(mu, eps) * mu / (0.25 * k.d1), 1.0, 1e-15);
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

/* A 3x3 system that needs a row exchange and is not symmetric (so a
   transposed reading of the row-major matrix gives another answer);
   singular matrices and NaNs refused with a reason. */
static void test_dense_solve(void) {
  double A[9] = {1, 2, 3, 4, 5, 6, 7, 8, 10}, b[3] = {6, 12, 21}, want[3] = {1, -2, 3};
  CHECK(rl_dense_solve(3, A, b, NULL) == RL_OK, "3x3 solve");
  for (int i = 0; i < 3; i++) CHECK_CLOSE(b[i], want[i], 1e-14);
  rl_err err;
  /* pivot 2 (1/2) leaves 2 - 1/2 4 = 0 exactly; a zero column */
  double S[4] = {1, 2, 2, 4}, s[2] = {1, 1};
  CHECK(rl_dense_solve(2, S, s, &err) == RL_EINVAL && strstr(err.msg, "singular") &&
        strstr(err.msg, "pivot 2"), "2x2 rank 1: %s", err.msg);
  double Z[9] = {1, 0, 2, 3, 0, 4, 5, 0, 6}, z[3] = {1, 1, 1};
  CHECK(rl_dense_solve(3, Z, z, &err) == RL_EINVAL && strstr(err.msg, "singular"), "%s", err.msg);
  double N[4] = {1, NAN, 0, 1}, nb[2] = {1, 1};
  CHECK(rl_dense_solve(2, N, nb, &err) == RL_EINVAL && strstr(err.msg, "NaN"), "%s", err.msg);
  CHECK(rl_dense_solve(0, N, nb, &err) == RL_EINVAL && strstr(err.msg, "0 x 0"), "%s", err.msg);
}

/* Known spectra: a diagonal matrix (sorted), the second-difference matrix
   (2 - 2 cos(k pi / (n + 1))) with its lower triangle garbage (only the
   upper one is read); a NaN refused. */
static void test_dense_eigenvalues(void) {
  double D[16] = {3, 0, 0, 0, 0, -1, 0, 0, 0, 0, 2, 0, 0, 0, 0, 0.5}, l[8], want[4] = {-1, 0.5, 2, 3};
  CHECK(rl_dense_sym_eigenvalues(4, D, l, NULL) == RL_OK, "diagonal");
  for (int i = 0; i < 4; i++) CHECK(l[i] == want[i], "diagonal: %g, want %g", l[i], want[i]);
  const int n = 8;
  double T[64];
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) T[i * n + j] = j < i ? 99 : j == i ? 2 : j == i + 1 ? -1 : 0;
  CHECK(rl_dense_sym_eigenvalues(n, T, l, NULL) == RL_OK, "second difference");
  for (int k = 1; k <= n; k++) CHECK_CLOSE(l[k - 1], 2 - 2 * cos(k * PI / (n + 1)), 1e-15);
  double lo, hi, E[4] = {2, 1, 1, 2};
  CHECK(rl_dense_sym_extremes(2, E, &lo, &hi, NULL) == RL_OK, "2x2");
  CHECK_CLOSE(lo, 1.0, 1e-15);
  CHECK_CLOSE(hi, 3.0, 1e-15);
  rl_err err;
  double N[4] = {1, NAN, NAN, 1};
  CHECK(rl_dense_sym_extremes(2, N, &lo, &hi, &err) == RL_EINVAL && strstr(err.msg, "NaN"), "%s",
        err.msg);
}

/* Two blobs a distance d apart: moving both along their line, together or
   against each other, gives K's extreme eigenvalues 1 +- eps/sqrt(d^2 +
   eps^2) (the H1 + d^2 H2 of M11-M12 times 4 pi eps) for d/eps from about
   1.2 to 2.5; at d = 2 eps the condition number is the golden ratio squared. */
static void test_two_blobs(void) {
  const double eps = 0.5, dir[3] = {0.48, -0.64, 0.6}; /* a unit vector */
  for (double d = 0.6; d < 1.3; d += 0.2) {
    double x[6] = {0.1, 0.2, 0.3}, K[144], lo, hi, R = sqrt(d * d + eps * eps);
    for (int c = 0; c < 3; c++) x[3 + c] = x[c] + d * dir[c];
    rl_mobility_matrix(2, x, eps, K);
    CHECK(rl_dense_sym_extremes(12, K, &lo, &hi, NULL) == RL_OK, "two blobs");
    CHECK(fabs(lo - (1 - eps / R)) <= 2e-15 && fabs(hi - (1 + eps / R)) <= 2e-15,
          "d = %g: %.17g %.17g, want 1 -+ %.17g", d, lo, hi, eps / R);
    if (fabs(d - 2 * eps) < 1e-9) CHECK_CLOSE(hi / lo, (3 + sqrt(5)) / 2, 1e-14);
  }
}

int main(void) {
  check_seed(12345);
  test_identity_d1_d2_q();
  test_self_term();
  test_singular_limits();
  test_curl_and_div();
  test_swap_symmetry();
  test_dense_solve();
  test_dense_eigenvalues();
  test_two_blobs();
  return check_report("test_kernel");
}
