/*
** The blobs' mobility matrix (kernel/mobility.h).
*/
#include "kernel/mobility.h"

#include "kernel/stokes.h"
#include "util/vec3.h"

/* M48: the blocks of pair (i, j), r = x_i - x_j, from the kernels of
   M11-M15: u = (H1 I + H2 r r^T) g - Q/2 [r]x m,
   w = -Q/2 [r]x g + (D1/4 I + D2/4 r r^T) m, times mu, scaled to K. */
void rl_mobility_matrix(size_t n, const double *x, double eps, double *K) {
  const size_t N = 6 * n;
  const double s = 4 * RL_PI * eps; /* 4 pi mu eps, with the 1/mu of the kernels */
  for (size_t i = 0; i < n; i++)
    for (size_t j = 0; j < n; j++) {
      double r[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]};
      rl_kernel k;
      rl_kernel_eval(rl_dot3(r, r), eps, &k);
      /* [r]x v = r x v as a matrix */
      double rx[3][3] = {{0, -r[2], r[1]}, {r[2], 0, -r[0]}, {-r[1], r[0], 0}};
      for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
          double uu = (a == b) * k.h1 + r[a] * r[b] * k.h2;
          double cross = -0.5 * k.q * rx[a][b];
          double ww = (a == b) * 0.25 * k.d1 + 0.25 * r[a] * r[b] * k.d2;
          /* unknowns (g, m/eps), results (u, eps w) */
          K[(6 * i + a) * N + 6 * j + b] = s * uu;
          K[(6 * i + a) * N + 6 * j + 3 + b] = s * eps * cross;
          K[(6 * i + 3 + a) * N + 6 * j + b] = s * eps * cross;
          K[(6 * i + 3 + a) * N + 6 * j + 3 + b] = s * eps * eps * ww;
        }
    }
}
