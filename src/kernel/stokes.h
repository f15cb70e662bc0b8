/*
** Regularized Stokeslet, rotlet and dipole kernels and their plain reference
** sums (docs/model.md, "Regularized kernels"). The fast sums the stepper
** uses are in kernel/stokes_fast.h.
*/
#ifndef RL_STOKES_H
#define RL_STOKES_H

#include <stddef.h>

/* The five radial kernels at squared distance r2 (docs/model.md M11-M15). */
typedef struct rl_kernel {
  double h1, h2, q, d1, d2;
} rl_kernel;

void rl_kernel_eval(double r2, double eps, rl_kernel *k);

/* One blob's own mobilities (M18): its velocity per force, 1/(4 pi mu eps),
   and its angular velocity per torque, 5/(16 pi mu eps^3). */
double rl_stokes_self_mobility(double mu, double eps);
double rl_stokes_self_rotational_mobility(double mu, double eps);

/* u and omega at an arbitrary point x from n sources X with g, m. */
void rl_stokes_at(const double x[3], size_t n, const double *X, const double *g,
                  const double *m, double eps, double mu, double u[3], double w[3]);

/*
** u and omega at every node from all nodes, self term included (M16-M18):
**   mu u(x) = sum_j g_j H1 + (g_j.r) r H2 + 1/2 (m_j x r) Q
**   mu w(x) = sum_j 1/2 (g_j x r) Q + 1/4 m_j D1 + 1/4 (m_j.r) r D2
** x, g, m, u, w hold n xyz triples. The plain reference loop: every ordered
** pair, one thread, fixed order. Tests and benchmarks compare against it.
*/
void rl_stokes_reference(size_t n, const double *x, const double *g,
                         const double *m, double eps, double mu,
                         double *u, double *w);

#endif
