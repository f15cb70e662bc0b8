/*
** Regularized Stokeslet, rotlet and dipole sums (model.md, "Regularized kernels").
** Blob phi_eps = 15 eps^4 / (8 pi (r^2+eps^2)^{7/2}).
*/
#ifndef RL_STOKES_H
#define RL_STOKES_H

#include <stddef.h>

/* The five radial kernels at squared distance r2 (model.md). */
typedef struct rl_kernel {
  double h1, h2, q, d1, d2;
} rl_kernel;

void rl_kernel_eval(double r2, double eps, rl_kernel *k);

/* u and omega at an arbitrary point x from n sources X with g, m. */
void rl_stokes_at(const double x[3], size_t n, const double *X, const double *g,
                  const double *m, double eps, double mu, double u[3], double w[3]);

/*
** u and omega at every node from all nodes, self term included:
**   mu u(x) = sum_j g_j H1 + (g_j.r) r H2 + 1/2 (m_j x r) Q
**   mu w(x) = sum_j 1/2 (g_j x r) Q + 1/4 m_j D1 + 1/4 (m_j.r) r D2
** x, g, m, u, w hold n xyz triples. The plain reference loop: every ordered
** pair, one thread, fixed order. Tests and benchmarks compare against it.
*/
void rl_stokes_reference(size_t n, const double *x, const double *g,
                         const double *m, double eps, double mu,
                         double *u, double *w);

/*
** The same sums, as used by the time stepper. Deterministic: the result does
** not depend on nthreads (fixed summation order).
*/
typedef struct rl_stokes rl_stokes;

rl_stokes *rl_stokes_new(size_t nmax);
void rl_stokes_free(rl_stokes *s);
int rl_stokes_set_threads(rl_stokes *s, int nthreads);
int rl_stokes_threads(const rl_stokes *s);
int rl_stokes_eval(rl_stokes *s, size_t n, const double *x, const double *g,
                   const double *m, double eps, double mu,
                   double *u, double *w);

#endif
