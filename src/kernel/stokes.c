/*
** Regularized Stokes kernels and the plain reference sum (docs/model.md,
** "Regularized kernels").
*/
#include "kernel/stokes.h"
#include "util/vec3.h"

#include <math.h>
#include <stdlib.h>

#define RL_8PI (8.0 * RL_PI)

void rl_kernel_eval(double r2, double eps, rl_kernel *k) {
  double e2 = eps * eps;
  double R2 = r2 + e2;
  double R = sqrt(R2);
  double R3 = R2 * R, R5 = R3 * R2, R7 = R5 * R2;
  k->h1 = (r2 + 2.0 * e2) / (RL_8PI * R3);                          /* H1, M11 */
  k->h2 = 1.0 / (RL_8PI * R3);                                      /* H2, M12 */
  k->q = (2.0 * r2 + 5.0 * e2) / (RL_8PI * R5);                     /* Q, M13 */
  k->d1 = (10.0 * e2 * e2 - 7.0 * e2 * r2 - 2.0 * r2 * r2) / (RL_8PI * R7); /* D1, M14 */
  k->d2 = (21.0 * e2 + 6.0 * r2) / (RL_8PI * R7);                   /* D2, M15 */
}

double rl_stokes_self_mobility(double mu, double eps) {
  return 1.0 / (4 * RL_PI * mu * eps); /* M18 */
}

double rl_stokes_self_rotational_mobility(double mu, double eps) {
  return 5.0 / (16 * RL_PI * mu * eps * eps * eps); /* M18 */
}

void rl_stokes_at(const double x[3], size_t n, const double *X, const double *g,
                  const double *m, double eps, double mu, double u[3], double w[3]) {
  double ux = 0, uy = 0, uz = 0, wx = 0, wy = 0, wz = 0;
  for (size_t j = 0; j < n; j++) {
    const double *gj = g + 3 * j, *mj = m + 3 * j;
    double r[3] = {x[0] - X[3 * j], x[1] - X[3 * j + 1], x[2] - X[3 * j + 2]};
    double r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    rl_kernel k;
    rl_kernel_eval(r2, eps, &k);
    double gr = gj[0] * r[0] + gj[1] * r[1] + gj[2] * r[2];
    double mr = mj[0] * r[0] + mj[1] * r[1] + mj[2] * r[2];
    double mxr[3] = {mj[1] * r[2] - mj[2] * r[1], mj[2] * r[0] - mj[0] * r[2],
                     mj[0] * r[1] - mj[1] * r[0]};
    double gxr[3] = {gj[1] * r[2] - gj[2] * r[1], gj[2] * r[0] - gj[0] * r[2],
                     gj[0] * r[1] - gj[1] * r[0]};
    /* mu u: Stokeslet + rotlet (M16); mu w: rotlet of g + dipole of m (M17) */
    ux += gj[0] * k.h1 + gr * r[0] * k.h2 + 0.5 * mxr[0] * k.q;
    uy += gj[1] * k.h1 + gr * r[1] * k.h2 + 0.5 * mxr[1] * k.q;
    uz += gj[2] * k.h1 + gr * r[2] * k.h2 + 0.5 * mxr[2] * k.q;
    wx += 0.5 * gxr[0] * k.q + 0.25 * mj[0] * k.d1 + 0.25 * mr * r[0] * k.d2;
    wy += 0.5 * gxr[1] * k.q + 0.25 * mj[1] * k.d1 + 0.25 * mr * r[1] * k.d2;
    wz += 0.5 * gxr[2] * k.q + 0.25 * mj[2] * k.d1 + 0.25 * mr * r[2] * k.d2;
  }
  u[0] = ux / mu, u[1] = uy / mu, u[2] = uz / mu;
  w[0] = wx / mu, w[1] = wy / mu, w[2] = wz / mu;
}

void rl_stokes_reference(size_t n, const double *x, const double *g,
                         const double *m, double eps, double mu,
                         double *u, double *w) {
  for (size_t i = 0; i < n; i++)
    rl_stokes_at(x + 3 * i, n, x, g, m, eps, mu, u + 3 * i, w + 3 * i);
}
