/*
** The mobility of blobs as a matrix (docs/model.md M41, M48): the 6x6
** block between two nodes, which the clamps' solve uses, and the matrix of
** n blobs, whose condition number (docs/PHYSICS.md, "Resolution in ds at
** fixed eps") says how close the discretisation is to having modes that the
** flow cannot move.
*/
#ifndef RL_MOBILITY_H
#define RL_MOBILITY_H

#include <stddef.h>

/*
** The 6x6 mobility block M (row-major) from the force and torque (g, m) at
** a node to the velocity and angular velocity (u, w) at a node r away
** (M16-M18 as a matrix, M41): (u, w) = M (g, m).
*/
void rl_mobility_block(const double r[3], double eps, double mu, double M[36]);

/*
** The dimensionless mobility of n blobs of radius eps at x (M48): the
** symmetric 6n x 6n matrix K with (u, eps w) = K (g, m / eps) /
** (4 pi mu eps), unknowns ordered node by node (g_k, m_k / eps). The
** diagonal blocks of one blob are I and 5/4 I. K is row-major, (6n)^2
** doubles, filled by the caller's buffer. Its eigenvalues:
** rl_dense_sym_extremes (kernel/dense.h).
*/
void rl_mobility_matrix(size_t n, const double *x, double eps, double *K);

#endif
