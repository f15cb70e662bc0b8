/*
** A discrete Kirchhoff rod: nodes, material frames, moduli, intrinsic
** curvature and twist Omega(s,t), tethers (docs/model.md, "State" to
** "Energy"). Nodes are 0-based here; the Lua binding numbers them from 1.
** Every call that can refuse takes an rl_err (may be NULL) that says why.
*/
#ifndef RL_ROD_H
#define RL_ROD_H

#include <stddef.h>

#include "util/err.h"

/* The largest node count a rod may have (its arrays stay far from
   overflowing a size_t). */
#define RL_ROD_NMAX ((size_t)1 << 28)

typedef struct rl_rod rl_rod;

/* Bending a1, a2, twist a3; shear b1, b2, stretch b3 (docs/model.md M5-M6). */
typedef struct rl_moduli {
  double a[3];
  double b[3];
} rl_moduli;

/* Energy split of docs/model.md M21-M22. */
typedef struct rl_energy {
  double bend, twist, shear, stretch, tether, total;
} rl_energy;

/* Helical bending wave, Eq. 4.11:
   Omega = (kappa1 cos(tau(s+sigma t)), -kappa2 sin(tau(s+sigma t)), 0). */
typedef struct rl_wave {
  double kappa1, kappa2, tau, sigma;
} rl_wave;

/* Omega of the wave at arc length s and time t (M30, Eq. 4.11). */
void rl_wave_omega(const rl_wave *w, double s, double t, double omega[3]);
/* The period at a fixed point, 2 pi / |tau sigma| (M31). */
double rl_wave_period(const rl_wave *w);

/* A user Omega(s,t) at n arc lengths s[i] and one time t, into omega[3i..3i+2]:
   one call per evaluation of the rod, so a scripted Omega pays its call
   overhead once. Returns RL_OK, or RL_ECALLBACK with a message in err. */
typedef int (*rl_omega_fn)(void *ctx, size_t n, const double *s, double t,
                           double *omega, rl_err *err);

typedef enum rl_omega_kind {
  RL_OMEGA_CONST,
  RL_OMEGA_WAVE,
  RL_OMEGA_FN
} rl_omega_kind;

typedef struct rl_tether {
  size_t node;
  double stiffness;
  double anchor[3];
} rl_tether;

/* Shapes: n >= 2 nodes, ds > 0. NULL on bad arguments or no memory. */
rl_rod *rl_rod_new_straight(size_t n, double ds, double perturb, rl_err *err); /* M24 */
rl_rod *rl_rod_new_helix(size_t n, double ds, double radius, double rise,
                         rl_err *err); /* M25 */
/* x: n xyz triples; frames: n times (D1, D2, D3), 9 doubles per node, each
   frame orthonormal and right-handed to 1e-8. */
rl_rod *rl_rod_new_points(size_t n, double ds, const double *x, const double *frames,
                          rl_err *err);
void rl_rod_free(rl_rod *rod);

size_t rl_rod_n(const rl_rod *rod);
double rl_rod_ds(const rl_rod *rod);
/* State: n xyz triples; n frames of 9 doubles (D1 xyz, D2 xyz, D3 xyz). */
const double *rl_rod_positions(const rl_rod *rod);
const double *rl_rod_frames(const rl_rod *rod);
/* The same for writing: the call counts as a change of the rod. */
double *rl_rod_positions_mut(rl_rod *rod);
double *rl_rod_frames_mut(rl_rod *rod);
/* Grows at every change of the state or the parameters: whoever caches
   what a rod gives (the sim's forces) compares it. */
unsigned long rl_rod_version(const rl_rod *rod);

/* Defaults: Table 4.2 (a = 3.5e-3, b = 0.8), Omega = 0, no tether. */
int rl_rod_set_moduli(rl_rod *rod, const rl_moduli *mod, rl_err *err);
rl_moduli rl_rod_moduli(const rl_rod *rod);

int rl_rod_set_omega_const(rl_rod *rod, const double omega[3], rl_err *err);
int rl_rod_set_omega_wave(rl_rod *rod, const rl_wave *wave, rl_err *err);
void rl_rod_set_omega_fn(rl_rod *rod, rl_omega_fn fn, void *ctx);
rl_omega_kind rl_rod_omega_kind(const rl_rod *rod);
/* Omega at arc length s (from node 0) and time t. */
int rl_rod_omega(const rl_rod *rod, double s, double t, double omega[3], rl_err *err);
const rl_wave *rl_rod_wave(const rl_rod *rod);       /* NULL unless RL_OMEGA_WAVE */
const double *rl_rod_omega_const(const rl_rod *rod); /* NULL unless RL_OMEGA_CONST */

/* Hookean tether S (P - X_node) added to g_node (M9, Eq. 4.6). */
int rl_rod_add_tether(rl_rod *rod, size_t node, double stiffness, const double anchor[3],
                      rl_err *err);
size_t rl_rod_ntethers(const rl_rod *rod);
const rl_tether *rl_rod_tether(const rl_rod *rod, size_t i);

/*
** Point force g and torque m each node applies to the fluid at time t (n xyz
** triples each, overwritten), and the energy split (may be NULL).
** Returns RL_OK or RL_ECALLBACK (Omega failed).
*/
int rl_rod_forces(rl_rod *rod, double t, double *g, double *m, rl_energy *e, rl_err *err);

/* Which point torque: the thesis' m of M8 (the default everywhere), or M47,
   the exact negative gradient of the discrete energy (M21) with respect to
   world rotations of the node frames, so that the power balance
   dE/dt = -sum(g.u + m.w) holds to round-off for a constant Omega. */
typedef enum rl_torque { RL_TORQUE_THESIS, RL_TORQUE_VARIATIONAL } rl_torque;
extern const char *const rl_torque_names[]; /* "thesis", "variational", NULL */
/* rl_rod_forces with the torque of choice; g and the energy are the same. */
int rl_rod_forces_torque(rl_rod *rod, double t, rl_torque torque, double *g, double *m,
                         rl_energy *e, rl_err *err);

/* Energy of each segment k (nodes k, k+1) at time t: 4 doubles per segment,
   bend, twist, shear, stretch; n-1 segments. */
int rl_rod_segment_energy(rl_rod *rod, double t, double *eseg, rl_err *err);

/*
** The bending and twist strains of n frames (9 doubles each: D1, D2, D3) at
** spacing ds, before Omega is taken off: per segment k, (D2'.D3, D3'.D1,
** D1'.D2) at the half point (docs/model.md M4), into 3 (n-1) doubles.
*/
void rl_frames_strains(size_t n, double ds, const double *frames, double *kappa);

/* The half-point frame of segment k (between nodes k and k+1), 9 doubles. */
void rl_rod_half_frame(const rl_rod *rod, size_t k, double dh[9]);

/* The unit quaternion (w, x, y, z) of a frame (D1, D2, D3 its rotation's
   columns), and the frame of any non-zero quaternion (normalised). */
void rl_frame_quat(const double d[9], double q[4]);
void rl_quat_frame(const double q[4], double d[9]);

/* Rotate frame k by angle |w| dt about w/|w| (Rodrigues, M20, Eq. 3.30). */
void rl_frame_rotate(double d[9], const double w[3], double dt);

#endif
