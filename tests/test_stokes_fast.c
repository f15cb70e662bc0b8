/*
** The fast Stokes sums against the plain reference loop, and determinism
** across thread counts, for the kernel alone and for a whole simulation.
*/
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "kernel/stokes.h"
#include "kernel/stokes_fast.h"
#include "step/sim.h"
#include "util/pool.h"
#include "util/vec3.h"

/* The error of the last rl_sim_step. */
static rl_err last_err;

/* Largest n tested: `test_stokes_fast small` keeps it low, for valgrind. */
static size_t max_n = (size_t)-1;

/* Nodes along a wavy curve with spacing ~ds, random forces and torques. */
static void random_config(size_t n, double ds, double *x, double *g, double *m) {
  for (size_t i = 0; i < n; i++) {
    x[3 * i] = 0.3 * check_uniform() + 0.5 * ds * (double)(i % 7);
    x[3 * i + 1] = 0.3 * check_uniform();
    x[3 * i + 2] = ds * (double)i + 0.05 * check_uniform();
    for (int c = 0; c < 3; c++) {
      g[3 * i + c] = check_uniform();
      m[3 * i + c] = 0.1 * check_uniform();
    }
  }
}

/* max |a - b| over max |b|, per field of n triples */
static double rel_err(size_t n, const double *a, const double *b) {
  double d = 0, scale = 0;
  for (size_t i = 0; i < 3 * n; i++) {
    d = fmax(d, fabs(a[i] - b[i]));
    scale = fmax(scale, fabs(b[i]));
  }
  return d / scale;
}

/*
** Bound on the normwise relative error: both sums round each of n terms, in
** different orders, and the kernels differ from the reference's by a few
** ulp, so the error grows like a random walk. Measured: at most 0.8 ulp
** times sqrt(n + 1) (n = 3), 0.6 at n = 1000; the bound allows 4.
*/
static double tolerance(size_t n) { return 4 * 2.2e-16 * sqrt((double)n + 1); }

static void test_against_reference(void) {
  const size_t sizes[] = {1, 2, 3, 7, 100, 257, 1000};
  const double epss[] = {0.05, 0.5, 3.0};
  double worst = 0;
  for (size_t a = 0; a < sizeof sizes / sizeof *sizes; a++) {
    size_t n = sizes[a];
    if (n > max_n) break;
    double *buf = malloc(21 * n * sizeof(double));
    double *x = buf, *g = x + 3 * n, *m = g + 3 * n, *u = m + 3 * n,
           *w = u + 3 * n, *ur = w + 3 * n, *wr = ur + 3 * n;
    rl_pool *pool = rl_pool_new();
    rl_stokes *s = pool ? rl_stokes_new(n + 5, pool) : NULL; /* nmax above n: a smaller n fits */
    CHECK(buf && s, "allocation");
    if (!buf || !s) return;
    CHECK(rl_pool_set_threads(pool, 2, NULL) == 0, "threads");
    for (size_t e = 0; e < sizeof epss / sizeof *epss; e++) {
      double eps = epss[e], mu = 8.9e-8;
      random_config(n, 0.1, x, g, m);
      rl_stokes_reference(n, x, g, m, eps, mu, ur, wr);
      CHECK(rl_stokes_eval(s, n, x, g, m, eps, mu, u, w, NULL) == 0, "eval n=%zu", n);
      double eu = rel_err(n, u, ur), ew = rel_err(n, w, wr);
      CHECK(eu <= tolerance(n), "n=%zu eps=%g: u relative error %.3g", n, eps, eu);
      CHECK(ew <= tolerance(n), "n=%zu eps=%g: w relative error %.3g", n, eps, ew);
      worst = fmax(worst, fmax(eu, ew) / tolerance(n));
    }
    rl_stokes_free(s);
    rl_pool_free(pool);
    free(buf);
  }
  printf("worst error / tolerance: %.3g\n", worst);
  /* A second, larger n past the first would overflow the buffers. */
  rl_pool *pool = rl_pool_new();
  rl_stokes *s = rl_stokes_new(4, pool);
  double z[15] = {0};
  rl_err err;
  CHECK(s && rl_stokes_eval(s, 5, z, z, z, 0.5, 1, z, z, &err) == RL_EINVAL &&
        strstr(err.msg, "5 nodes"), "n > nmax rejected: %s", err.msg);
  CHECK(rl_pool_set_threads(pool, 0, &err) == RL_EINVAL && strstr(err.msg, "'threads'"),
        "0 threads rejected: %s", err.msg);
  CHECK(rl_pool_set_threads(pool, RL_POOL_MAX_THREADS + 1, NULL) == RL_EINVAL,
        "too many threads rejected");
  CHECK(rl_stokes_new(4, NULL) == NULL && rl_stokes_new(0, pool) == NULL, "bad arguments");
  rl_stokes_free(s);
  rl_pool_free(pool);
}

static void test_thread_counts(void) {
  const size_t sizes[] = {3, 100, 257, 1000};
  for (size_t a = 0; a < sizeof sizes / sizeof *sizes; a++) {
    size_t n = sizes[a];
    if (n > max_n) break;
    double *buf = malloc(21 * n * sizeof(double));
    double *x = buf, *g = x + 3 * n, *m = g + 3 * n, *u1 = m + 3 * n,
           *w1 = u1 + 3 * n, *u = w1 + 3 * n, *w = u + 3 * n;
    rl_pool *pool = rl_pool_new();
    rl_stokes *s = pool ? rl_stokes_new(n, pool) : NULL;
    CHECK(buf && s, "allocation");
    if (!buf || !s) return;
    random_config(n, 0.1, x, g, m);
    rl_stokes_eval(s, n, x, g, m, 0.5, 8.9e-8, u1, w1, NULL);
    for (int t = 2; t <= 4; t++) {
      CHECK(rl_pool_set_threads(pool, t, NULL) == 0 && rl_pool_threads(pool) == t, "t=%d", t);
      for (int rep = 0; rep < 3; rep++) {
        memset(u, 0, 3 * n * sizeof(double));
        memset(w, 0, 3 * n * sizeof(double));
        rl_stokes_eval(s, n, x, g, m, 0.5, 8.9e-8, u, w, NULL);
        CHECK(memcmp(u, u1, 3 * n * sizeof(double)) == 0, "n=%zu u, %d threads", n, t);
        CHECK(memcmp(w, w1, 3 * n * sizeof(double)) == 0, "n=%zu w, %d threads", n, t);
      }
    }
    rl_stokes_free(s);
    rl_pool_free(pool);
    free(buf);
  }
}

static void count_task(void *ctx, size_t k) { ((int *)ctx)[k]++; }

/* rl_pool_run runs every task exactly once, on any thread count, also
   between two sums on the same pool. */
static void test_parallel(void) {
  enum { NTASK = 1000 };
  static int hits[NTASK];
  rl_pool *pool = rl_pool_new();
  rl_stokes *s = pool ? rl_stokes_new(8, pool) : NULL;
  double x[24] = {0}, u[24], w[24];
  for (int t = 1; t <= 4 && s; t++) {
    rl_pool_set_threads(pool, t, NULL);
    for (size_t ntask = 0; ntask <= NTASK; ntask += 333) {
      memset(hits, 0, sizeof hits);
      CHECK(rl_pool_run(pool, ntask, count_task, hits, NULL) == 0, "parallel");
      int ok = 1;
      for (size_t k = 0; k < NTASK; k++) ok &= hits[k] == (k < ntask);
      CHECK(ok, "%zu tasks on %d threads: each once", ntask, t);
      CHECK(rl_stokes_eval(s, 8, x, x, x, 0.5, 1, u, w, NULL) == 0, "eval between");
    }
  }
  CHECK(rl_pool_run(pool, RL_POOL_MAX_TASKS + 1, count_task, hits, NULL) == RL_EINVAL,
        "too many tasks");
  rl_stokes_free(s);
  rl_pool_free(pool);
}

/* The thesis' standard relaxation (Table 4.3), stepped with t threads. */
static rl_rod *run_sim(int threads, long steps) {
  rl_rod *rod = rl_rod_new_straight(100, 0.1, 0, NULL);
  double om[3] = {1, 0, RL_PI / 2};
  rl_rod_set_omega_const(rod, om, NULL);
  rl_sim_params p = {8.9e-8, 0.5, 1e-7};
  rl_sim *sim = rl_sim_new(&p, &rod, 1, NULL);
  CHECK(sim && rl_sim_set_threads(sim, threads, NULL) == RL_OK, "sim with %d threads", threads);
  CHECK(sim && rl_sim_step(sim, steps, &last_err) == RL_OK, "%s", last_err.msg);
  rl_sim_free(sim);
  return rod;
}

static void test_sim_threads(void) {
  rl_rod *a = run_sim(1, 50), *b = run_sim(2, 50);
  size_t n = rl_rod_n(a);
  CHECK(memcmp(rl_rod_positions(a), rl_rod_positions(b), 3 * n * sizeof(double)) == 0,
        "positions differ between 1 and 2 threads");
  CHECK(memcmp(rl_rod_frames(a), rl_rod_frames(b), 9 * n * sizeof(double)) == 0,
        "frames differ between 1 and 2 threads");
  /* The rod did move: the comparison is not between two initial states. */
  rl_rod *c = rl_rod_new_straight(100, 0.1, 0, NULL);
  CHECK(memcmp(rl_rod_frames(a), rl_rod_frames(c), 9 * n * sizeof(double)) != 0,
        "the rod did not move");
  rl_rod_free(a);
  rl_rod_free(b);
  rl_rod_free(c);
}

int main(int argc, char **argv) {
  if (argc > 1 && strcmp(argv[1], "small") == 0) max_n = 100;
  test_against_reference();
  test_thread_counts();
  test_parallel();
  test_sim_threads();
  return check_report("test_stokes_fast");
}
