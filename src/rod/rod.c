/*
** Discrete Kirchhoff rod mechanics (docs/model.md M1-M9, M21-M25, M30-M31, M47).
*/
#include "rod/rod.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "util/vec3.h"

struct rl_rod {
  size_t n;
  double ds;
  double *x;      /* n xyz */
  double *d;      /* n frames: D1, D2, D3 */
  rl_moduli mod;
  rl_omega_kind omega_kind;
  double omega[3];
  rl_wave wave;
  rl_omega_fn omega_fn;
  void *omega_ctx;
  rl_tether *tethers;
  size_t ntethers;
  double *quat;      /* n unit quaternions of the frames, scratch of forces() */
  double *seg_s;     /* n-1 arc lengths s_{k+1/2} */
  double *seg_omega; /* n-1 Omega triples of the current evaluation */
  unsigned long version;
};


const char *const rl_torque_names[] = {"thesis", "variational", NULL};

static rl_rod *rod_alloc(size_t n, double ds, rl_err *err) {
  if (n < 2 || n > RL_ROD_NMAX) {
    rl_err_set(err, RL_EINVAL, "'n' must be at least 2 nodes%s, got %zu",
               n < 2 ? "" : " and at most 2^28", n);
    return NULL;
  }
  if (!(ds > 0) || !isfinite(ds)) {
    rl_err_set(err, RL_EINVAL, "'ds' must be a positive number, got %g", ds);
    return NULL;
  }
  rl_rod *rod = calloc(1, sizeof *rod);
  if (!rod) {
    rl_err_set(err, RL_ENOMEM, "no memory for a rod of %zu nodes", n);
    return NULL;
  }
  rod->n = n;
  rod->ds = ds;
  rod->x = malloc(3 * n * sizeof *rod->x);
  rod->d = malloc(9 * n * sizeof *rod->d);
  rod->quat = malloc(4 * n * sizeof *rod->quat);
  rod->seg_s = malloc((n - 1) * sizeof *rod->seg_s);
  rod->seg_omega = malloc(3 * (n - 1) * sizeof *rod->seg_omega);
  if (!rod->x || !rod->d || !rod->quat || !rod->seg_s || !rod->seg_omega) {
    rl_rod_free(rod);
    rl_err_set(err, RL_ENOMEM, "no memory for a rod of %zu nodes", n);
    return NULL;
  }
  for (size_t k = 0; k + 1 < n; k++) rod->seg_s[k] = ((double)k + 0.5) * ds; /* s_{k+1/2} */
  for (int i = 0; i < 3; i++) {
    rod->mod.a[i] = 3.5e-3; /* Table 4.2 */
    rod->mod.b[i] = 0.8;
  }
  rod->omega_kind = RL_OMEGA_CONST;
  return rod;
}

void rl_rod_free(rl_rod *rod) {
  if (!rod) return;
  free(rod->x);
  free(rod->d);
  free(rod->tethers);
  free(rod->quat);
  free(rod->seg_s);
  free(rod->seg_omega);
  free(rod);
}

/* M24 (Eq. 4.1), with the thesis code's optional perturbation xi. */
rl_rod *rl_rod_new_straight(size_t n, double ds, double xi, rl_err *err) {
  if (!isfinite(xi)) {
    rl_err_set(err, RL_EINVAL, "'perturb' must be finite, got %g", xi);
    return NULL;
  }
  rl_rod *rod = rod_alloc(n, ds, err);
  if (!rod) return NULL;
  double c = cos(xi), s = sin(xi);
  for (size_t k = 0; k < n; k++) {
    double *x = rod->x + 3 * k, *d = rod->d + 9 * k;
    x[0] = 0;
    x[1] = 0;
    x[2] = (1 + xi) * (double)k * ds;
    double frame[9] = {1, 0, 0, 0, c, -s, 0, s, c};
    memcpy(d, frame, sizeof frame);
  }
  if (!isfinite(rod->x[3 * n - 1])) {
    rl_err_set(err, RL_EINVAL, "'perturb' = %g puts the last node at infinity", xi);
    rl_rod_free(rod);
    return NULL;
  }
  return rod;
}

/*
** M25 (Eq. 4.10): x = -r sin(2 pi k ds/S), y = r - r cos(2 pi k ds/S), z = h k ds/S
** with S = sqrt((2 pi r)^2 + h^2). D3 is the forward-difference tangent. D2 is
** minus the Frenet normal at the segment's mid angle (exactly normal to that
** chord) and D1 = D2 x D3 the binormal, so the start's bending strain is
** +kappa, as an intrinsic (kappa, 0, tau) expects. The last node copies its
** neighbour's frame. As printed, Eq. 4.10 winds clockwise about +z: the
** helix is left-handed (torsion -tau).
*/
rl_rod *rl_rod_new_helix(size_t n, double ds, double r, double h, rl_err *err) {
  if (!(r > 0) || !isfinite(r) || !isfinite(h)) {
    rl_err_set(err, RL_EINVAL, "helix radius must be > 0 and rise finite, got %g, %g", r, h);
    return NULL;
  }
  rl_rod *rod = rod_alloc(n, ds, err);
  if (!rod) return NULL;
  double S = sqrt(4 * RL_PI * RL_PI * r * r + h * h);
  for (size_t k = 0; k < n; k++) {
    double phi = 2 * RL_PI * (double)k * ds / S;
    double *x = rod->x + 3 * k;
    x[0] = -r * sin(phi);
    x[1] = r - r * cos(phi);
    x[2] = h * (double)k * ds / S;
  }
  for (size_t k = 0; k + 1 < n; k++) {
    double *d = rod->d + 9 * k;
    const double *x0 = rod->x + 3 * k, *x1 = x0 + 3;
    double t[3] = {x1[0] - x0[0], x1[1] - x0[1], x1[2] - x0[2]};
    double len = sqrt(rl_dot3(t, t));
    double phim = 2 * RL_PI * ((double)k + 0.5) * ds / S;
    double nrm[3] = {-sin(phim), -cos(phim), 0};
    for (int c = 0; c < 3; c++) d[6 + c] = t[c] / len;
    /* Remove the round-off component along D3 before normalising. */
    double p = rl_dot3(nrm, d + 6);
    for (int c = 0; c < 3; c++) nrm[c] -= p * d[6 + c];
    double nl = sqrt(rl_dot3(nrm, nrm));
    for (int c = 0; c < 3; c++) d[3 + c] = nrm[c] / nl;
    rl_cross3(d + 3, d + 6, d);
  }
  memcpy(rod->d + 9 * (n - 1), rod->d + 9 * (n - 2), 9 * sizeof(double));
  return rod;
}

static int frame_ok(const double *d) {
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double e = rl_dot3(d + 3 * i, d + 3 * j) - (i == j);
      if (!(fabs(e) <= 1e-8)) return 0;
    }
  double c[3];
  rl_cross3(d, d + 3, c);
  return rl_dot3(c, d + 6) > 0;
}

rl_rod *rl_rod_new_points(size_t n, double ds, const double *x, const double *frames,
                          rl_err *err) {
  rl_rod *rod = rod_alloc(n, ds, err);
  if (!rod) return NULL;
  for (size_t k = 0; k < n; k++) {
    if (!isfinite(x[3 * k]) || !isfinite(x[3 * k + 1]) || !isfinite(x[3 * k + 2])) {
      rl_err_set(err, RL_EINVAL, "point %zu is not finite", k + 1);
      rl_rod_free(rod);
      return NULL;
    }
    if (!frame_ok(frames + 9 * k)) {
      rl_err_set(err, RL_EINVAL, "frame %zu is not orthonormal and right-handed "
                 "(D1 x D2 = D3) to 1e-8", k + 1);
      rl_rod_free(rod);
      return NULL;
    }
  }
  if (!rod) return NULL;
  memcpy(rod->x, x, 3 * n * sizeof(double));
  memcpy(rod->d, frames, 9 * n * sizeof(double));
  return rod;
}

size_t rl_rod_n(const rl_rod *rod) { return rod->n; }
double rl_rod_ds(const rl_rod *rod) { return rod->ds; }
const double *rl_rod_positions(const rl_rod *rod) { return rod->x; }
const double *rl_rod_frames(const rl_rod *rod) { return rod->d; }
unsigned long rl_rod_version(const rl_rod *rod) { return rod->version; }

double *rl_rod_positions_mut(rl_rod *rod) {
  rod->version++;
  return rod->x;
}

double *rl_rod_frames_mut(rl_rod *rod) {
  rod->version++;
  return rod->d;
}

int rl_rod_set_moduli(rl_rod *rod, const rl_moduli *mod, rl_err *err) {
  static const char *const names[6] = {"a1", "a2", "a3", "b1", "b2", "b3"};
  for (int i = 0; i < 6; i++) {
    double v = i < 3 ? mod->a[i] : mod->b[i - 3];
    if (!(v >= 0) || !isfinite(v))
      return rl_err_set(err, RL_EINVAL, "'%s' must be a finite number >= 0, got %g",
                        names[i], v);
  }
  rod->mod = *mod;
  rod->version++;
  return RL_OK;
}

rl_moduli rl_rod_moduli(const rl_rod *rod) { return rod->mod; }

int rl_rod_set_omega_const(rl_rod *rod, const double omega[3], rl_err *err) {
  if (!isfinite(omega[0]) || !isfinite(omega[1]) || !isfinite(omega[2]))
    return rl_err_set(err, RL_EINVAL, "Omega must be finite, got (%g, %g, %g)", omega[0],
                      omega[1], omega[2]);
  rod->omega_kind = RL_OMEGA_CONST;
  memcpy(rod->omega, omega, sizeof rod->omega);
  rod->version++;
  return RL_OK;
}

int rl_rod_set_omega_wave(rl_rod *rod, const rl_wave *wave, rl_err *err) {
  if (!isfinite(wave->kappa1) || !isfinite(wave->kappa2) || !isfinite(wave->tau) ||
      !isfinite(wave->sigma))
    return rl_err_set(err, RL_EINVAL, "kappa, tau and sigma must be finite numbers");
  rod->omega_kind = RL_OMEGA_WAVE;
  rod->wave = *wave;
  rod->version++;
  return RL_OK;
}

void rl_rod_set_omega_fn(rl_rod *rod, rl_omega_fn fn, void *ctx) {
  rod->omega_kind = RL_OMEGA_FN;
  rod->omega_fn = fn;
  rod->omega_ctx = ctx;
  rod->version++;
}

rl_omega_kind rl_rod_omega_kind(const rl_rod *rod) { return rod->omega_kind; }

const rl_wave *rl_rod_wave(const rl_rod *rod) {
  return rod->omega_kind == RL_OMEGA_WAVE ? &rod->wave : NULL;
}

const double *rl_rod_omega_const(const rl_rod *rod) {
  return rod->omega_kind == RL_OMEGA_CONST ? rod->omega : NULL;
}

void rl_wave_omega(const rl_wave *w, double s, double t, double om[3]) {
  double ph = w->tau * (s + w->sigma * t); /* M30, Eq. 4.11 */
  om[0] = w->kappa1 * cos(ph);
  om[1] = -w->kappa2 * sin(ph);
  om[2] = 0;
}

double rl_wave_period(const rl_wave *w) {
  return 2 * RL_PI / fabs(w->tau * w->sigma); /* M31 */
}

/* Omega at the n arc lengths s, into om. */
static int omega_at(const rl_rod *rod, size_t n, const double *s, double t, double *om,
                    rl_err *err) {
  switch (rod->omega_kind) {
  case RL_OMEGA_CONST:
    for (size_t k = 0; k < n; k++) memcpy(om + 3 * k, rod->omega, 3 * sizeof(double));
    return RL_OK;
  case RL_OMEGA_WAVE:
    for (size_t k = 0; k < n; k++) rl_wave_omega(&rod->wave, s[k], t, om + 3 * k);
    return RL_OK;
  case RL_OMEGA_FN:
    return rod->omega_fn(rod->omega_ctx, n, s, t, om, err) ? RL_ECALLBACK : RL_OK;
  }
  return rl_err_set(err, RL_EINVAL, "unknown kind of Omega");
}

int rl_rod_omega(const rl_rod *rod, double s, double t, double om[3], rl_err *err) {
  return omega_at(rod, 1, &s, t, om, err);
}

/* Omega at every s_{k+1/2} into seg_omega. */
static int fill_omega(rl_rod *rod, double t, rl_err *err) {
  return omega_at(rod, rod->n - 1, rod->seg_s, t, rod->seg_omega, err);
}

int rl_rod_add_tether(rl_rod *rod, size_t node, double stiffness, const double anchor[3],
                      rl_err *err) {
  if (node >= rod->n)
    return rl_err_set(err, RL_EINVAL, "'node' must be in 1..%zu, got %zu", rod->n, node + 1);
  if (!(stiffness >= 0) || !isfinite(stiffness))
    return rl_err_set(err, RL_EINVAL, "'stiffness' must be a finite number >= 0, got %g",
                      stiffness);
  if (!isfinite(anchor[0]) || !isfinite(anchor[1]) || !isfinite(anchor[2]))
    return rl_err_set(err, RL_EINVAL, "'anchor' must be finite, got (%g, %g, %g)", anchor[0],
                      anchor[1], anchor[2]);
  rl_tether *t = realloc(rod->tethers, (rod->ntethers + 1) * sizeof *t);
  if (!t) return rl_err_set(err, RL_ENOMEM, "no memory for a tether");
  rod->tethers = t;
  t[rod->ntethers].node = node;
  t[rod->ntethers].stiffness = stiffness;
  memcpy(t[rod->ntethers].anchor, anchor, 3 * sizeof(double));
  rod->ntethers++;
  rod->version++;
  return RL_OK;
}

size_t rl_rod_ntethers(const rl_rod *rod) { return rod->ntethers; }

const rl_tether *rl_rod_tether(const rl_rod *rod, size_t i) {
  return i < rod->ntethers ? &rod->tethers[i] : NULL;
}

/* Unit quaternion (w, x, y, z) of the rotation matrix with columns c0, c1, c2
   (Shepperd's method: branch on the largest diagonal for accuracy). */
static void mat_to_quat(const double m[3][3], double q[4]) {
  double tr = m[0][0] + m[1][1] + m[2][2];
  if (tr >= m[0][0] && tr >= m[1][1] && tr >= m[2][2]) {
    double s = 2 * sqrt(1 + tr);
    q[0] = 0.25 * s;
    q[1] = (m[2][1] - m[1][2]) / s;
    q[2] = (m[0][2] - m[2][0]) / s;
    q[3] = (m[1][0] - m[0][1]) / s;
  } else if (m[0][0] >= m[1][1] && m[0][0] >= m[2][2]) {
    double s = 2 * sqrt(1 + m[0][0] - m[1][1] - m[2][2]);
    q[0] = (m[2][1] - m[1][2]) / s;
    q[1] = 0.25 * s;
    q[2] = (m[0][1] + m[1][0]) / s;
    q[3] = (m[0][2] + m[2][0]) / s;
  } else if (m[1][1] >= m[2][2]) {
    double s = 2 * sqrt(1 + m[1][1] - m[0][0] - m[2][2]);
    q[0] = (m[0][2] - m[2][0]) / s;
    q[1] = (m[0][1] + m[1][0]) / s;
    q[2] = 0.25 * s;
    q[3] = (m[1][2] + m[2][1]) / s;
  } else {
    double s = 2 * sqrt(1 + m[2][2] - m[0][0] - m[1][1]);
    q[0] = (m[1][0] - m[0][1]) / s;
    q[1] = (m[0][2] + m[2][0]) / s;
    q[2] = (m[1][2] + m[2][1]) / s;
    q[3] = 0.25 * s;
  }
}

/* The unit quaternion of a frame: the rotation with columns D1, D2, D3. */
static void frame_quat(const double *d, double q[4]) {
  double m[3][3];
  for (int r = 0; r < 3; r++)
    for (int c = 0; c < 3; c++) m[r][c] = d[3 * c + r];
  mat_to_quat(m, q);
}

/* The frame (columns D1, D2, D3 into d) of the rotation of quaternion q,
   which need not be of unit length: 2 / |q|^2 normalises R(q). */
static void quat_frame(const double *q, double d[9]) {
  double w = q[0], x = q[1], y = q[2], z = q[3];
  double s2 = 2 / (w * w + x * x + y * y + z * z);
  d[0] = 1 - s2 * (y * y + z * z), d[1] = s2 * (x * y + w * z), d[2] = s2 * (x * z - w * y);
  d[3] = s2 * (x * y - w * z), d[4] = 1 - s2 * (x * x + z * z), d[5] = s2 * (y * z + w * x);
  d[6] = s2 * (x * z + w * y), d[7] = s2 * (y * z - w * x), d[8] = 1 - s2 * (x * x + y * y);
}

void rl_frame_quat(const double d[9], double q[4]) { frame_quat(d, q); }
void rl_quat_frame(const double q[4], double d[9]) { quat_frame(q, d); }

/*
** M2: D^i_{k+1/2} = sqrt(A_k) D^i_k with A_k = sum_i D^i_{k+1} (D^i_k)^T, the
** principal root: half the rotation angle about the same axis. In
** quaternions, (q_k + q_{k+1}) / |q_k + q_{k+1}| with q_{k+1} taken in q_k's
** hemisphere; dh gets its columns D1, D2, D3.
*/
static void half_from_quats(const double *q0, const double *q1, double dh[9]) {
  double sg = q0[0] * q1[0] + q0[1] * q1[1] + q0[2] * q1[2] + q0[3] * q1[3] < 0 ? -1 : 1;
  double q[4] = {q0[0] + sg * q1[0], q0[1] + sg * q1[1], q0[2] + sg * q1[2],
                 q0[3] + sg * q1[3]};
  quat_frame(q, dh);
}

void rl_rod_half_frame(const rl_rod *rod, size_t k, double dh[9]) {
  double q0[4], q1[4];
  frame_quat(rod->d + 9 * k, q0);
  frame_quat(rod->d + 9 * (k + 1), q1);
  half_from_quats(q0, q1, dh);
}

/* Shear and stretch strains of a segment (M3): dx = X_{k+1} - X_k. */
static void shear_strains(const double dh[9], const double dx[3], double ids, double gam[3]) {
  for (int i = 0; i < 3; i++) gam[i] = rl_dot3(dh + 3 * i, dx) * ids - (i == 2);
}

/* Bending and twist strains of a segment (M4), before Omega is taken off:
   frames d0, d1 of its nodes, dh of its half point. */
static void segment_strains(const double *d0, const double *d1, const double dh[9],
                            double ids, double kap[3]) {
  double dd[9];
  for (int c = 0; c < 9; c++) dd[c] = d1[c] - d0[c];
  /* kappa_1 from D2', kappa_2 from D3', kappa_3 from D1' */
  kap[0] = rl_dot3(dd + 3, dh + 6) * ids;
  kap[1] = rl_dot3(dd + 6, dh) * ids;
  kap[2] = rl_dot3(dd, dh + 3) * ids;
}

/* sum_i c_i s_i D^i_{k+1/2}: the internal force from b and gamma (M5) or
   the internal moment from a and the strains minus Omega (M6). */
static void resultant(const double c[3], const double strain[3], const double dh[9],
                      double out[3]) {
  out[0] = out[1] = out[2] = 0;
  for (int i = 0; i < 3; i++) {
    double f = c[i] * strain[i];
    for (int k = 0; k < 3; k++) out[k] += f * dh[3 * i + k];
  }
}

/* Bend, twist, shear and stretch energy of a segment (M21). */
static void segment_energy(const rl_moduli *mod, const double kap[3], const double gam[3],
                           double ds, double e[4]) {
  const double *a = mod->a, *b = mod->b;
  e[0] = 0.5 * ds * (a[0] * kap[0] * kap[0] + a[1] * kap[1] * kap[1]);
  e[1] = 0.5 * ds * a[2] * kap[2] * kap[2];
  e[2] = 0.5 * ds * (b[0] * gam[0] * gam[0] + b[1] * gam[1] * gam[1]);
  e[3] = 0.5 * ds * b[2] * gam[2] * gam[2];
}

/* A segment's share of the point force (M7) and torque (M8) on its nodes:
   g_k = F_{k+1/2} - F_{k-1/2};
   m_k = N_{k+1/2} - N_{k-1/2} + 1/2 [dX_{k+1/2} x F_{k+1/2} + dX_{k-1/2} x F_{k-1/2}]. */
static void add_point_loads(const double F[3], const double N[3], const double dx[3],
                            double *g0, double *m0) {
  double xf[3], *g1 = g0 + 3, *m1 = m0 + 3;
  rl_cross3(dx, F, xf);
  for (int c = 0; c < 3; c++) {
    g0[c] += F[c];
    g1[c] -= F[c];
    m0[c] += N[c] + 0.5 * xf[c];
    m1[c] += -N[c] + 0.5 * xf[c];
  }
}

/*
** A segment's share of the point force g (M7) and of the variational torque
** (M47), m = -dE/dtheta exactly,
** for world rotations dtheta of the node frames (the rotations of M20). With
** r = c q_k q_{k+1}^* and s = vec(r) / (2 (1 + r_0)), the half-point frame
** (M2) turns by dphi = (dth_k + dth_{k+1})/2 + (dth_k - dth_{k+1}) x s; the
** strains of M3-M4 give dE = dth_{k+1}.B_{k+1} - dth_k.B_k + dphi.V with
** B_j = sum_i N^i D^{a(i)}_j x Dh^{b(i)}, (a, b) = (2, 3), (3, 1), (1, 2), and
** V = F x dX + sum_i N^i Dh^{b(i)} x (D^{a(i)}_{k+1} - D^{a(i)}_k).
** q0, q1: the nodes' quaternions; nc: the scalars N^i = a_i (kappa_i - Omega_i).
*/
static void add_variational_loads(const double *q0, const double *q1, const double *d0,
                                  const double *d1, const double dh[9], const double nc[3],
                                  const double F[3], const double dx[3], double *g0,
                                  double *m0) {
  double *g1 = g0 + 3, *m1 = m0 + 3;
  double qq = q0[0] * q1[0] + q0[1] * q1[1] + q0[2] * q1[2] + q0[3] * q1[3];
  double c = qq < 0 ? -1 : 1, r0 = c * qq; /* the hemisphere of M2 */
  double v0xv1[3], sv[3], V[3], B0[3] = {0, 0, 0}, B1[3] = {0, 0, 0};
  rl_cross3(q0 + 1, q1 + 1, v0xv1);
  for (int j = 0; j < 3; j++)
    sv[j] = c * (q1[0] * q0[1 + j] - q0[0] * q1[1 + j] - v0xv1[j]) / (2 * (1 + r0));
  rl_cross3(F, dx, V);
  for (int i = 0; i < 3; i++) {
    const int a = 3 * ((i + 1) % 3), b = 3 * ((i + 2) % 3);
    double dd[3] = {d1[a] - d0[a], d1[a + 1] - d0[a + 1], d1[a + 2] - d0[a + 2]}, t[3];
    rl_cross3(dh + b, dd, t);
    for (int j = 0; j < 3; j++) V[j] += nc[i] * t[j];
    rl_cross3(d0 + a, dh + b, t);
    for (int j = 0; j < 3; j++) B0[j] += nc[i] * t[j];
    rl_cross3(d1 + a, dh + b, t);
    for (int j = 0; j < 3; j++) B1[j] += nc[i] * t[j];
  }
  double sxV[3];
  rl_cross3(sv, V, sxV);
  for (int j = 0; j < 3; j++) {
    g0[j] += F[j];
    g1[j] -= F[j];
    m0[j] += B0[j] - 0.5 * V[j] - sxV[j];
    m1[j] += -B1[j] - 0.5 * V[j] + sxV[j];
  }
}

/* A tether's force S (P - X) on its node (M9, Eq. 4.6); returns its energy (M22). */
static double add_tether_force(const rl_tether *th, const double *x, double *g) {
  double dp[3] = {th->anchor[0] - x[0], th->anchor[1] - x[1], th->anchor[2] - x[2]};
  if (g)
    for (int c = 0; c < 3; c++) g[c] += th->stiffness * dp[c];
  return 0.5 * th->stiffness * rl_dot3(dp, dp);
}

void rl_frames_strains(size_t n, double ds, const double *frames, double *kappa) {
  double q0[4], q1[4], dh[9];
  if (n < 2) return;
  frame_quat(frames, q1);
  for (size_t k = 0; k + 1 < n; k++) {
    memcpy(q0, q1, sizeof q0);
    frame_quat(frames + 9 * (k + 1), q1);
    half_from_quats(q0, q1, dh);
    segment_strains(frames + 9 * k, frames + 9 * (k + 1), dh, 1 / ds, kappa + 3 * k);
  }
}

/* g, m and eseg may each be NULL; torque chooses m (M8 or M47). */
static int forces(rl_rod *rod, double t, rl_torque torque, double *g, double *m,
                  rl_energy *e, double *eseg, rl_err *err) {
  int rc = fill_omega(rod, t, err);
  if (rc) return rc;
  const size_t n = rod->n;
  const double ds = rod->ds, ids = 1 / ds;
  for (size_t k = 0; k < n; k++) frame_quat(rod->d + 9 * k, rod->quat + 4 * k);
  double esum[4] = {0, 0, 0, 0}, eth = 0;
  if (g) memset(g, 0, 3 * n * sizeof *g);
  if (m) memset(m, 0, 3 * n * sizeof *m);
  for (size_t k = 0; k + 1 < n; k++) {
    const double *d0 = rod->d + 9 * k, *d1 = d0 + 9;
    const double *x0 = rod->x + 3 * k, *x1 = x0 + 3;
    const double *om = rod->seg_omega + 3 * k;
    double dh[9], gam[3], kap[3], F[3], N[3], es[4];
    double dx[3] = {x1[0] - x0[0], x1[1] - x0[1], x1[2] - x0[2]};
    half_from_quats(rod->quat + 4 * k, rod->quat + 4 * (k + 1), dh);
    shear_strains(dh, dx, ids, gam);
    segment_strains(d0, d1, dh, ids, kap);
    for (int i = 0; i < 3; i++) kap[i] -= om[i]; /* M4: strain minus intrinsic */
    resultant(rod->mod.b, gam, dh, F);
    resultant(rod->mod.a, kap, dh, N);
    segment_energy(&rod->mod, kap, gam, ds, es);
    for (int i = 0; i < 4; i++) esum[i] += es[i];
    if (eseg) memcpy(eseg + 4 * k, es, sizeof es);
    if (g && m && torque == RL_TORQUE_VARIATIONAL) {
      double nc[3];
      for (int i = 0; i < 3; i++) nc[i] = rod->mod.a[i] * kap[i]; /* N^i of M6 */
      add_variational_loads(rod->quat + 4 * k, rod->quat + 4 * (k + 1), d0, d1, dh, nc, F, dx,
                            g + 3 * k, m + 3 * k);
    } else if (g && m) {
      add_point_loads(F, N, dx, g + 3 * k, m + 3 * k);
    }
  }
  for (size_t i = 0; i < rod->ntethers; i++) {
    const rl_tether *th = &rod->tethers[i];
    eth += add_tether_force(th, rod->x + 3 * th->node, g ? g + 3 * th->node : NULL);
  }
  if (e) {
    e->bend = esum[0];
    e->twist = esum[1];
    e->shear = esum[2];
    e->stretch = esum[3];
    e->tether = eth;
    e->total = esum[0] + esum[1] + esum[2] + esum[3] + eth;
  }
  return RL_OK;
}

int rl_rod_forces(rl_rod *rod, double t, double *g, double *m, rl_energy *e, rl_err *err) {
  return forces(rod, t, RL_TORQUE_THESIS, g, m, e, NULL, err);
}

int rl_rod_forces_torque(rl_rod *rod, double t, rl_torque torque, double *g, double *m,
                         rl_energy *e, rl_err *err) {
  return forces(rod, t, torque, g, m, e, NULL, err);
}

int rl_rod_segment_energy(rl_rod *rod, double t, double *eseg, rl_err *err) {
  return forces(rod, t, RL_TORQUE_THESIS, NULL, NULL, NULL, eseg, err);
}

/* Rodrigues: rotate each D^i by |w| dt about w/|w| (M20, Eq. 3.29-3.30). */
void rl_frame_rotate(double d[9], const double w[3], double dt) {
  double wn = sqrt(rl_dot3(w, w));
  if (wn == 0) return;
  double th = wn * dt, iw = 1 / wn;
  double nx[3] = {w[0] * iw, w[1] * iw, w[2] * iw};
  double c = cos(th), s = sin(th);
  for (int i = 0; i < 3; i++) {
    double *v = d + 3 * i, nv[3];
    rl_cross3(nx, v, nv);
    double p = rl_dot3(nx, v) * (1 - c);
    for (int k = 0; k < 3; k++) v[k] = v[k] * c + nv[k] * s + nx[k] * p;
  }
}
