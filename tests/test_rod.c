/*
** Rod mechanics (docs/model.md M2-M9, M21): forces
** as the gradient of the energy, invariance under rigid motions, frames,
** the discrete stress-free shapes, the thesis initial shapes.
*/
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "fixtures.h"
#include "rod/rod.h"
#include "step/sim.h"

/* The error of the last rl_sim_step. */
static rl_err last_err;

#define PI 3.14159265358979323846

/*
** dE/de along (dX, dtheta) against -sum(g.dX + m.dtheta). g is the exact
** position gradient of the discrete energy; m, the thesis' discrete torque,
** is its frame gradient only to O(kappa ds), so the frame trials compare
** against the scale of the work, sum |g.dX| + |m.dtheta|.
*/
static void test_gradient(void) {
  size_t n = 40;
  rl_rod *rod = messy_rod(n, 0.1);
  double *g = malloc(6 * n * sizeof *g), *m = g + 3 * n;
  double *dX = malloc(6 * n * sizeof *dX), *dth = dX + 3 * n;
  double *x0 = malloc(12 * n * sizeof *x0), *d0 = x0 + 3 * n;
  rl_energy e;
  rl_rod_forces(rod, 0, g, m, &e, NULL);
  memcpy(x0, rl_rod_positions(rod), 3 * n * sizeof *x0);
  memcpy(d0, rl_rod_frames(rod), 9 * n * sizeof *d0);
  for (int trial = 0; trial < 6; trial++) {
    double pred = 0, scale = 0, ph[6];
    for (int c = 0; c < 6; c++) ph[c] = 2 * PI * check_uniform();
    for (size_t i = 0; i < 3 * n; i++) {
      /* trials 0-2 random, 3-5 smooth; positions only, frames only, both */
      double k = (double)(i / 3);
      int c = (int)(i % 3);
      double a = trial < 3 ? check_uniform() : sin(0.3 * k + ph[c]);
      double b = trial < 3 ? check_uniform() : cos(0.2 * k + ph[3 + c]);
      dX[i] = (trial % 3 == 1) ? 0 : a;
      dth[i] = (trial % 3 == 0) ? 0 : b;
      pred -= g[i] * dX[i] + m[i] * dth[i];
      scale += fabs(g[i] * dX[i]) + fabs(m[i] * dth[i]);
    }
    double h = 1e-6, ep[2];
    for (int s = 0; s < 2; s++) {
      double sg = s ? -h : h;
      double *x = rl_rod_positions_mut(rod), *d = rl_rod_frames_mut(rod);
      memcpy(x, x0, 3 * n * sizeof *x);
      memcpy(d, d0, 9 * n * sizeof *d);
      for (size_t k = 0; k < n; k++) {
        for (int c = 0; c < 3; c++) x[3 * k + c] += sg * dX[3 * k + c];
        rl_frame_rotate(d + 9 * k, dth + 3 * k, sg);
      }
      ep[s] = energy_of(rod, 0);
    }
    double fd = (ep[0] - ep[1]) / (2 * h);
    if (trial % 3 == 0)
      CHECK(fabs(fd - pred) < 1e-7 * fabs(pred), "trial %d: dE = %.12g, -g.dX = %.12g", trial,
            fd, pred);
    else
      CHECK(fabs(fd - pred) < 0.01 * scale,
            "trial %d: dE = %.10g, -(g.dX + m.dth) = %.10g, scale %.10g", trial, fd, pred, scale);
  }
  free(g);
  free(dX);
  free(x0);
  rl_rod_free(rod);
}

static void rotmat(const double ax[3], double ang, double R[3][3]) {
  double nrm = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
  double n[3] = {ax[0] / nrm, ax[1] / nrm, ax[2] / nrm}, c = cos(ang), s = sin(ang);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) R[i][j] = (i == j) * c + (1 - c) * n[i] * n[j];
  R[0][1] -= s * n[2], R[0][2] += s * n[1], R[1][0] += s * n[2];
  R[1][2] -= s * n[0], R[2][0] -= s * n[1], R[2][1] += s * n[0];
}

static void apply(double R[3][3], const double *v, double *out) {
  for (int i = 0; i < 3; i++) out[i] = R[i][0] * v[0] + R[i][1] * v[1] + R[i][2] * v[2];
}

/* X -> R X + c, D -> R D: energy unchanged, g and m turned by R (no tether:
   its anchor is fixed in space). */
static void test_rigid_motion(void) {
  size_t n = 30;
  rl_rod *a = rl_rod_new_helix(n, 0.1, 0.5, 2.5, NULL);
  double om[3] = {1.2, -0.4, 0.9};
  rl_rod_set_omega_const(a, om, NULL);
  double *xa = rl_rod_positions_mut(a);
  for (size_t i = 0; i < 3 * n; i++) xa[i] += 0.01 * check_uniform();
  double R[3][3], ax[3] = {0.3, -1, 0.5}, shift[3] = {2, -3, 7};
  rotmat(ax, 1.1, R);
  double *xb = malloc(3 * n * sizeof *xb), *db = malloc(9 * n * sizeof *db);
  for (size_t k = 0; k < n; k++) {
    apply(R, xa + 3 * k, xb + 3 * k);
    for (int c = 0; c < 3; c++) xb[3 * k + c] += shift[c];
    for (int i = 0; i < 3; i++) apply(R, rl_rod_frames(a) + 9 * k + 3 * i, db + 9 * k + 3 * i);
  }
  rl_rod *b = rl_rod_new_points(n, 0.1, xb, db, NULL);
  CHECK(b != NULL, "rotated rod accepted");
  rl_rod_set_omega_const(b, om, NULL);
  double *ga = malloc(12 * n * sizeof *ga), *ma = ga + 3 * n, *gb = ma + 3 * n, *mb = gb + 3 * n;
  rl_energy ea, eb;
  rl_rod_forces(a, 0, ga, ma, &ea, NULL);
  rl_rod_forces(b, 0, gb, mb, &eb, NULL);
  CHECK_CLOSE(eb.total / ea.total, 1.0, 1e-12);
  CHECK_CLOSE(eb.bend / ea.bend, 1.0, 1e-12);
  CHECK_CLOSE(eb.twist / ea.twist, 1.0, 1e-12);
  double gmax = 0, mmax = 0, gerr = 0, merr = 0;
  for (size_t k = 0; k < n; k++) {
    double rg[3], rm[3];
    apply(R, ga + 3 * k, rg);
    apply(R, ma + 3 * k, rm);
    for (int c = 0; c < 3; c++) {
      gmax = fmax(gmax, fabs(rg[c]));
      mmax = fmax(mmax, fabs(rm[c]));
      gerr = fmax(gerr, fabs(rg[c] - gb[3 * k + c]));
      merr = fmax(merr, fabs(rm[c] - mb[3 * k + c]));
    }
  }
  CHECK(gerr <= 1e-11 * gmax, "g turns with the rod: err %g of %g", gerr, gmax);
  CHECK(merr <= 1e-11 * mmax, "m turns with the rod: err %g of %g", merr, mmax);
  /* a free rod exerts no net force on the fluid */
  double net[3] = {0, 0, 0};
  for (size_t k = 0; k < n; k++)
    for (int c = 0; c < 3; c++) net[c] += ga[3 * k + c];
  CHECK(fabs(net[0]) + fabs(net[1]) + fabs(net[2]) < 1e-12 * gmax, "net force %g", net[0]);
  free(xb), free(db), free(ga);
  rl_rod_free(a), rl_rod_free(b);
}

/* Max |x - y| over n triples. */
static double maxdiff(const double *x, const double *y, size_t n) {
  double d = 0;
  for (size_t i = 0; i < n; i++) d = fmax(d, fabs(x[i] - y[i]));
  return d;
}

/* Step the rod and return how far its nodes moved. */
static double moved(rl_rod *rod, long steps) {
  size_t n = rl_rod_n(rod);
  double *x0 = malloc(3 * n * sizeof *x0);
  memcpy(x0, rl_rod_positions(rod), 3 * n * sizeof *x0);
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, &rod, 1, NULL);
  int rc = rl_sim_step(sim, steps, &last_err);
  CHECK(rc == RL_OK, "stepping: %s", last_err.msg);
  double d = maxdiff(x0, rl_rod_positions(rod), 3 * n);
  rl_sim_free(sim);
  free(x0);
  return d;
}

static void test_stress_free_straight(void) {
  rl_rod *rod = rl_rod_new_straight(50, 0.1, 0, NULL);
  rl_energy e;
  double g[150], m[150];
  rl_rod_forces(rod, 0, g, m, &e, NULL);
  CHECK(e.total < 1e-28, "straight rod energy %g", e.total);
  double d = moved(rod, 200);
  CHECK(d < 1e-12, "straight rod with Omega = 0 moved %g um in 200 steps", d);
  rl_rod_free(rod);
}

/* Each frame turned from the last about the body axis Omega/|Omega| by theta,
   2 sin(theta/2) = |Omega| ds; each node at X_k + ds D3_{k+1/2}. */
static rl_rod *discrete_helix(size_t n, double ds, const double om[3]) {
  double *x = calloc(3 * n, sizeof *x), *d = calloc(9 * n, sizeof *d);
  double on = sqrt(om[0] * om[0] + om[1] * om[1] + om[2] * om[2]);
  double th = 2 * asin(on * ds / 2);
  double d0[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  memcpy(d, d0, sizeof d0);
  for (size_t k = 0; k + 1 < n; k++) {
    const double *dk = d + 9 * k;
    double axis[3];
    for (int c = 0; c < 3; c++) axis[c] = om[0] * dk[c] + om[1] * dk[3 + c] + om[2] * dk[6 + c];
    double half[9];
    memcpy(half, dk, sizeof half);
    rl_frame_rotate(half, axis, th / 2 / on);
    memcpy(d + 9 * (k + 1), dk, 9 * sizeof *d);
    rl_frame_rotate(d + 9 * (k + 1), axis, th / on);
    for (int c = 0; c < 3; c++) x[3 * (k + 1) + c] = x[3 * k + c] + ds * half[6 + c];
  }
  rl_rod *rod = rl_rod_new_points(n, ds, x, d, NULL);
  rl_rod_set_omega_const(rod, om, NULL);
  free(x), free(d);
  return rod;
}

static void test_stress_free_helix(void) {
  double om[3] = {1, 0, PI / 2};
  rl_rod *rod = discrete_helix(100, 0.1, om);
  CHECK(rod != NULL, "discrete helix built");
  rl_energy e;
  double g[300], m[300];
  rl_rod_forces(rod, 0, g, m, &e, NULL);
  CHECK(e.total < 1e-26, "discrete helix energy %g", e.total);
  double d = moved(rod, 200);
  CHECK(d < 1e-11, "discrete helix of Omega moved %g um in 200 steps", d);
  rl_rod_free(rod);
  /* and a sanity check that the test can see motion: wrong Omega moves it */
  double om2[3] = {1.1, 0, PI / 2};
  rod = discrete_helix(100, 0.1, om);
  rl_rod_set_omega_const(rod, om2, NULL);
  d = moved(rod, 200);
  CHECK(d > 1e-6, "a helix off its Omega moves (%g um)", d);
  rl_rod_free(rod);
}

static double frame_error(const rl_rod *rod) {
  double err = 0;
  const double *d = rl_rod_frames(rod);
  for (size_t k = 0; k < rl_rod_n(rod); k++) {
    const double *f = d + 9 * k;
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) {
        double p = f[3 * i] * f[3 * j] + f[3 * i + 1] * f[3 * j + 1] + f[3 * i + 2] * f[3 * j + 2];
        err = fmax(err, fabs(p - (i == j)));
      }
    double c[3] = {f[1] * f[5] - f[2] * f[4], f[2] * f[3] - f[0] * f[5], f[0] * f[4] - f[1] * f[3]};
    err = fmax(err, maxdiff(c, f + 6, 3));
  }
  return err;
}

static void test_frames_stay_orthonormal(void) {
  rl_rod *rod = rl_rod_new_straight(60, 0.1, 0, NULL);
  double om[3] = {1, 0, PI / 2};
  rl_rod_set_omega_const(rod, om, NULL);
  moved(rod, 2000);
  double err = frame_error(rod);
  CHECK(err < 1e-12, "frames orthonormal after 2000 steps: error %g", err);
  rl_rod_free(rod);
}

static void test_initial_shapes(void) {
  /* Eq. 4.1 with the perturbation xi */
  double xi = 1e-3;
  rl_rod *s = rl_rod_new_straight(5, 0.1, xi, NULL);
  CHECK_CLOSE(rl_rod_positions(s)[3 * 4 + 2], (1 + xi) * 0.4, 1e-15);
  CHECK_CLOSE(rl_rod_frames(s)[9 * 2 + 5], -sin(xi), 1e-15); /* D2 z */
  CHECK_CLOSE(rl_rod_frames(s)[9 * 2 + 7], sin(xi), 1e-15);  /* D3 y */
  CHECK(frame_error(s) < 1e-15, "perturbed frames orthonormal");
  rl_rod_free(s);
  /* Eq. 4.10: node 1 at the origin, every node on the cylinder of radius r
     about the axis (0, r, z), z = h k ds / S; D3 along the forward chord */
  double r = 0.5, h = 2.5, S = sqrt(4 * PI * PI * r * r + h * h);
  size_t n = 150;
  rl_rod *hx = rl_rod_new_helix(n, 0.1, r, h, NULL);
  const double *x = rl_rod_positions(hx), *d = rl_rod_frames(hx);
  CHECK(fabs(x[0]) + fabs(x[1]) + fabs(x[2]) == 0, "helix starts at the origin");
  double worst = 0, worst_t = 0;
  for (size_t k = 0; k < n; k++) {
    const double *p = x + 3 * k;
    worst = fmax(worst, fabs(hypot(p[0], p[1] - r) - r));
    worst = fmax(worst, fabs(p[2] - h * 0.1 * (double)k / S));
    if (k + 1 < n) {
      double t[3] = {p[3] - p[0], p[4] - p[1], p[5] - p[2]};
      double tn = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
      for (int c = 0; c < 3; c++) worst_t = fmax(worst_t, fabs(t[c] / tn - d[9 * k + 6 + c]));
    }
  }
  CHECK(worst < 1e-14, "helix nodes on the cylinder: %g", worst);
  CHECK(worst_t < 1e-14, "D3 along the forward chord: %g", worst_t);
  CHECK(frame_error(hx) < 1e-14, "helix frames orthonormal: %g", frame_error(hx));
  /* the thesis' L = 14.8907: the polygon's length */
  double L = 0;
  for (size_t k = 0; k + 1 < n; k++) {
    const double *p = x + 3 * k;
    L += sqrt((p[3] - p[0]) * (p[3] - p[0]) + (p[4] - p[1]) * (p[4] - p[1]) +
              (p[5] - p[2]) * (p[5] - p[2]));
  }
  CHECK(fabs(L - 14.8907) < 5e-5, "helix length %.6f vs the thesis' 14.8907", L);
  /* its strains are those of the (kappa, tau) of Eq. 4.7-4.8, bending +kappa
     and, the printed helix being left-handed, twist -tau: with that Omega the
     bend and twist energies nearly vanish, against 1/2 a kappa^2 L straight */
  double kap = 4 * PI * PI * r / (4 * PI * PI * r * r + h * h), tau = 2 * PI * h / (4 * PI * PI * r * r + h * h);
  double om[3] = {kap, 0, -tau}, g[450], m[450];
  rl_energy e;
  rl_rod_set_omega_const(hx, om, NULL);
  rl_rod_forces(hx, 0, g, m, &e, NULL);
  double straight = 0.5 * 3.5e-3 * kap * kap * 0.1 * (double)(n - 1);
  CHECK(e.bend < 0.01 * straight, "helix start bend energy %g vs straight %g", e.bend, straight);
  CHECK(e.twist < 0.01 * 0.5 * 3.5e-3 * tau * tau * 14.9, "helix start twist energy %g", e.twist);
  om[2] = tau;
  rl_rod_set_omega_const(hx, om, NULL);
  rl_rod_forces(hx, 0, g, m, &e, NULL);
  CHECK(e.twist > 0.5 * 3.5e-3 * tau * tau * 14.9, "right-handed twist is far from it: %g", e.twist);
  rl_rod_free(hx);
}

/* D_{k+1/2} = sqrt(A_k) D_k: the turn from D_k to the half frame equals the
   turn from the half frame to D_{k+1}, for turns up to nearly pi. */
static void test_half_frame(void) {
  for (int trial = 0; trial < 20; trial++) {
    double x[6] = {0, 0, 0, 0, 0, 0.1}, d[18] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    double w0[3] = {check_uniform(), check_uniform(), check_uniform()}, w1[3] = {check_uniform(), check_uniform(), check_uniform()};
    rl_frame_rotate(d, w0, 1.0);
    memcpy(d + 9, d, 9 * sizeof *d);
    double wn = sqrt(w1[0] * w1[0] + w1[1] * w1[1] + w1[2] * w1[2]);
    rl_frame_rotate(d + 9, w1, (0.1 + 2.9 * trial / 19.0) / wn); /* turns 0.1 .. 3.0 rad */
    rl_rod *rod = rl_rod_new_points(2, 0.1, x, d, NULL);
    double dh[9], a1[3][3], a2[3][3], err = 0;
    rl_rod_half_frame(rod, 0, dh);
    for (int r = 0; r < 3; r++)
      for (int c = 0; c < 3; c++) {
        a1[r][c] = a2[r][c] = 0;
        for (int i = 0; i < 3; i++) {
          a1[r][c] += dh[3 * i + r] * d[3 * i + c];
          a2[r][c] += d[9 + 3 * i + r] * dh[3 * i + c];
        }
        err = fmax(err, fabs(a1[r][c] - a2[r][c]));
      }
    CHECK(err < 1e-13, "trial %d: half turns differ by %g", trial, err);
    double tr = a1[0][0] + a1[1][1] + a1[2][2]; /* 1 + 2 cos(half angle) */
    double half = acos(fmin(1, fmax(-1, (tr - 1) / 2)));
    CHECK(fabs(2 * half - (0.1 + 2.9 * trial / 19.0)) < 1e-7, "trial %d: half angle %g", trial, half);
    rl_rod_free(rod);
  }
}

/* A refused call returns its error with a message that names what is wrong. */
#define REFUSED(call, text)                                                             \
  do {                                                                                  \
    rl_err e_ = {0, ""};                                                                \
    int bad_ = (call);                                                                  \
    CHECK(bad_ && e_.code == RL_EINVAL && strstr(e_.msg, text), "%s: '%s' lacks '%s'", #call, \
          e_.msg, text);                                                                \
  } while (0)

static void test_bad_input(void) {
  REFUSED(rl_rod_new_straight(1, 0.1, 0, &e_) == NULL, "'n' must be at least 2 nodes, got 1");
  REFUSED(rl_rod_new_straight(RL_ROD_NMAX + 1, 0.1, 0, &e_) == NULL, "at most");
  REFUSED(rl_rod_new_straight(10, 0, 0, &e_) == NULL, "'ds' must be a positive number, got 0");
  REFUSED(rl_rod_new_straight(10, -1, 0, &e_) == NULL, "'ds'");
  REFUSED(rl_rod_new_straight(10, 0.1, NAN, &e_) == NULL, "'perturb'");
  REFUSED(rl_rod_new_helix(10, 0.1, 0, 1, &e_) == NULL, "helix radius");
  double x[6] = {0, 0, 0, 0, 0, 0.1}, d[18] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 0, 0, 1, 0, 0, 0, -1};
  REFUSED(rl_rod_new_points(2, 0.1, x, d, &e_) == NULL, "frame 2 is not orthonormal");
  d[17] = 1;
  x[4] = INFINITY;
  REFUSED(rl_rod_new_points(2, 0.1, x, d, &e_) == NULL, "point 2 is not finite");
  rl_rod *rod = rl_rod_new_straight(10, 0.1, 0, NULL);
  double a[3] = {0, 0, 0}, inf[3] = {0, INFINITY, 0};
  REFUSED(rl_rod_add_tether(rod, 10, 1, a, &e_), "'node' must be in 1..10, got 11");
  REFUSED(rl_rod_add_tether(rod, 0, -1, a, &e_), "'stiffness'");
  REFUSED(rl_rod_add_tether(rod, 0, 1, inf, &e_), "'anchor'");
  rl_moduli bad = {{1, 1, 1}, {1, -1, 1}};
  REFUSED(rl_rod_set_moduli(rod, &bad, &e_), "'b2' must be a finite number >= 0, got -1");
  REFUSED(rl_rod_set_omega_const(rod, inf, &e_), "Omega must be finite");
  rl_wave w = {1, 1, NAN, 1};
  REFUSED(rl_rod_set_omega_wave(rod, &w, &e_), "finite");
  CHECK(rl_rod_ntethers(rod) == 0 && rl_rod_omega_const(rod)[1] == 0, "nothing changed");
  unsigned long v = rl_rod_version(rod);
  rl_rod_set_omega_const(rod, a, NULL);
  CHECK(rl_rod_version(rod) > v, "a change counts");
  rl_rod_free(rod);
}

int main(void) {
  check_seed(4242);
  test_gradient();
  test_rigid_motion();
  test_stress_free_straight();
  test_stress_free_helix();
  test_frames_stay_orthonormal();
  test_initial_shapes();
  test_half_frame();
  test_bad_input();
  return check_report("test_rod");
}
