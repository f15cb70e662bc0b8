/*
** Local drag (kernel/local.h, docs/model.md M50-M51).
*/
#include "kernel/local.h"

#include <math.h>
#include <string.h>

#include "util/vec3.h"

int rl_drag_default(double mu, double a, double q, rl_drag *d) {
  const double lg = log(2 * q / a);
  if (!(lg > 0.5)) return -1;
  d->perp = 4 * RL_PI * mu / (lg + 0.5); /* M51 */
  d->par = 2 * RL_PI * mu / (lg - 0.5);
  d->rot = 2 * RL_PI * mu * a * a;
  return 0;
}

double rl_local_length(size_t n, size_t k, double ds) {
  return k == 0 || k + 1 == n ? 0.5 * ds : ds;
}

/* M50: u = [(g.t) t / zeta_par + (g - (g.t) t) / zeta_perp] / l, w = m / (zeta_r l). */
static void node_drag(const rl_drag *drag, const double t[3], double l, const double g[3],
                      const double m[3], double u[3], double w[3]) {
  const double gt = rl_dot3(g, t), cperp = 1 / (drag->perp * l), cpar = 1 / (drag->par * l);
  const double crot = 1 / (drag->rot * l);
  for (int c = 0; c < 3; c++) {
    u[c] = cperp * (g[c] - gt * t[c]) + cpar * gt * t[c];
    w[c] = crot * m[c];
  }
}

void rl_local_block(const rl_drag *drag, size_t n, double ds, const double *d, size_t k,
                    double M[36]) {
  const double *t = d + 9 * k + 6, l = rl_local_length(n, k, ds);
  const double cperp = 1 / (drag->perp * l), cpar = 1 / (drag->par * l);
  memset(M, 0, 36 * sizeof *M);
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) M[6 * i + j] = (cpar - cperp) * t[i] * t[j] + cperp * (i == j);
    M[6 * (3 + i) + 3 + i] = 1 / (drag->rot * l);
  }
}

void rl_local_rod(const rl_drag *drag, size_t n, double ds, const double *d, const double *g,
                  const double *m, double *u, double *w) {
  for (size_t k = 0; k < n; k++)
    node_drag(drag, d + 9 * k + 6, rl_local_length(n, k, ds), g + 3 * k, m + 3 * k, u + 3 * k,
              w + 3 * k);
}
