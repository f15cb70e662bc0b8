/*
** The mobility of n blobs as a matrix, and its condition number
** (docs/PHYSICS.md, "Resolution in ds at fixed eps"): how close the
** discretisation is to having modes that the flow cannot move.
*/
#ifndef RL_MOBILITY_H
#define RL_MOBILITY_H

#include <stddef.h>

/*
** The dimensionless mobility of n blobs of radius eps at x (docs/model.md
** M48): the symmetric 6n x 6n matrix K with (u, eps w) = K (g, m / eps) /
** (4 pi mu eps), unknowns ordered node by node (g_k, m_k / eps). The
** diagonal blocks of one blob are I and 5/4 I. K is row-major, (6n)^2
** doubles, filled by the caller's buffer. Its eigenvalues:
** rl_dense_sym_extremes (kernel/dense.h).
*/
void rl_mobility_matrix(size_t n, const double *x, double eps, double *K);

#endif
