/*
** Local (resistive-force) drag: each node's force and torque against its
** own velocity and spin only, with per-length coefficients split along the
** node's director D3 (docs/model.md M50-M51). The alternative to the
** regularized flow of kernel/stokes.h, selected by rodlab.sim{
** hydrodynamics = "local" }.
*/
#ifndef RL_LOCAL_H
#define RL_LOCAL_H

#include <stddef.h>

/* Drag per length: force per (velocity x length) across and along the
   director, torque per (angular velocity x length) for any spin. 0 in
   rl_sim_params means the default of rl_drag_default. */
typedef struct rl_drag {
  double perp, par, rot;
} rl_drag;

/*
** M51: Gray-Hancock's coefficients for a filament of radius a and length
** q, zeta_perp = 4 pi mu / (ln(2q/a) + 1/2), zeta_par = 2 pi mu / (ln(2q/a)
** - 1/2), and zeta_r = 2 pi mu a^2, the rotational drag per length of a line
** of the model's rotlets (M44). Returns 0, or -1 (d untouched) when ln(2q/a)
** <= 1/2, where zeta_par has no positive value.
*/
int rl_drag_default(double mu, double a, double q, rl_drag *d);

/* The share of the rod's length node k of n carries: ds inside, ds/2 at
   either end, so that the nodes' lengths add up to (n - 1) ds. */
double rl_local_length(size_t n, size_t k, double ds);

/* M50: the 6x6 mobility block (row-major, (u, w) = M (g, m)) of node k of a
   rod of n nodes at spacing ds whose frames are d (9 doubles per node, D3
   last). No coupling: the off-diagonal 3x3 blocks are zero. */
void rl_local_block(const rl_drag *drag, size_t n, double ds, const double *d, size_t k,
                    double M[36]);

/* M50 at every node of one rod: u, w (n xyz triples) from g, m. */
void rl_local_rod(const rl_drag *drag, size_t n, double ds, const double *d, const double *g,
                  const double *m, double *u, double *w);

#endif
