/*
** The blobs' mobility: one block, and the matrix (kernel/mobility.h).
*/
#include "kernel/mobility.h"

#include "kernel/stokes.h"
#include "util/vec3.h"

/* M41: the blocks of M16-M17 for r = x_p - x_q,
   u = (H1 I + H2 r r^T) g - Q/2 [r]x m,  w = -Q/2 [r]x g + (D1/4 I + D2/4 r r^T) m,
   over mu. */
void rl_mobility_block(const double r[3], double eps, double mu, double M[36]) {
  rl_kernel k;
  rl_kernel_eval(rl_dot3(r, r), eps, &k);
  /* [r]x, so that [r]x v = r x v; f x r = -[r]x f */
  const double rx[3][3] = {{0, -r[2], r[1]}, {r[2], 0, -r[0]}, {-r[1], r[0], 0}};
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double rr = r[i] * r[j], id = i == j;
      M[6 * i + j] = (k.h1 * id + k.h2 * rr) / mu;                  /* u from g, M16 */
      M[6 * i + 3 + j] = -0.5 * k.q * rx[i][j] / mu;                /* u from m, M16 */
      M[6 * (3 + i) + j] = -0.5 * k.q * rx[i][j] / mu;              /* w from g, M17 */
      M[6 * (3 + i) + 3 + j] = 0.25 * (k.d1 * id + k.d2 * rr) / mu; /* w from m, M17 */
    }
}

/* M48: the blocks of M41 at mu = 1, scaled: K_ij = 4 pi eps D M_ij D with
   D = diag(I, eps I), for the unknowns (g, m/eps) and results (u, eps w). */
void rl_mobility_matrix(size_t n, const double *x, double eps, double *K) {
  const size_t N = 6 * n;
  const double s = 4 * RL_PI * eps; /* 4 pi mu eps, with the 1/mu of the kernels */
  for (size_t i = 0; i < n; i++)
    for (size_t j = 0; j < n; j++) {
      double r[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]};
      double M[36];
      rl_mobility_block(r, eps, 1, M);
      for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
          K[(6 * i + a) * N + 6 * j + b] = s * M[6 * a + b];
          K[(6 * i + a) * N + 6 * j + 3 + b] = s * eps * M[6 * a + 3 + b];
          K[(6 * i + 3 + a) * N + 6 * j + b] = s * eps * M[6 * (3 + a) + b];
          K[(6 * i + 3 + a) * N + 6 * j + 3 + b] = s * eps * eps * M[6 * (3 + a) + 3 + b];
        }
    }
}
