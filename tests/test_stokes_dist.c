/*
** The Stokes sums split into parts (what the MPI ranks of
** kernel/stokes_dist.c each compute), emulated in one process: the parts'
** node ranges, and u, w bit-identical to rl_stokes_eval for any number of
** parts and threads; a sim whose sums go through a hook that does the same
** steps bit-identically to a plain one. The real MPI exchange is tested by
** tests/cli/test_mpi.sh.
*/
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "kernel/stokes_fast.h"
#include "step/sim.h"
#include "util/pool.h"
#include "util/vec3.h"

/* The parts' ranges are consecutive, cover 0..n-1 and do not depend on
   anything but n, the number of parts and the part. */
static void test_split(void) {
  const size_t sizes[] = {1, 7, 100, 513, 6400};
  for (size_t a = 0; a < sizeof sizes / sizeof *sizes; a++)
    for (int np = 1; np <= 20; np++) {
      size_t next = 0, largest = 0;
      for (int p = 0; p < np; p++) {
        size_t j0, j1;
        rl_stokes_split(sizes[a], np, p, &j0, &j1);
        CHECK(j0 == next && j1 >= j0, "n=%zu, %d parts: part %d is %zu..%zu after %zu",
              sizes[a], np, p, j0, j1, next);
        next = j1;
        if (j1 - j0 > largest) largest = j1 - j0;
      }
      CHECK(next == sizes[a], "n=%zu, %d parts cover %zu nodes", sizes[a], np, next);
      if (np == 1) CHECK(largest == sizes[a], "one part holds all");
    }
  /* The work is shared: with 2 parts the first (long) rows go to part 0,
     which gets fewer nodes than half. */
  size_t j0, j1;
  rl_stokes_split(6400, 2, 0, &j0, &j1);
  CHECK(j0 == 0 && j1 > 1000 && j1 < 3200, "6400 nodes, 2 parts: part 0 has %zu", j1);
}

/*
** Each part on its own sums object and pool, as on its own rank: all rows
** first, then the folds in part order on one carry indexed by node, as the
** ranks pass it on. u and w of each part's nodes are taken from its own
** output arrays (what the gather collects).
*/
static void emulate(size_t n, int np, int threads, const double *x, const double *g,
                    const double *m, double *u, double *w) {
  rl_pool **pools = calloc((size_t)np, sizeof *pools);
  rl_stokes **ss = calloc((size_t)np, sizeof *ss);
  double *out = malloc(6 * n * (size_t)np * sizeof(double));
  double *carry = malloc(6 * n * sizeof(double));
  for (size_t i = 0; i < 6 * n; i++) carry[i] = NAN; /* part 0 must ignore it */
  for (int p = 0; p < np; p++) {
    pools[p] = rl_pool_new();
    rl_pool_set_threads(pools[p], threads, NULL);
    ss[p] = rl_stokes_new(n, pools[p]);
    double *up = out + 6 * n * (size_t)p, *wp = up + 3 * n;
    CHECK(rl_stokes_part_rows(ss[p], n, x, g, m, 0.5, 8.9e-8, np, p, up, wp, NULL) == RL_OK,
          "rows of part %d", p);
  }
  for (int p = 0; p < np; p++) {
    size_t j0, j1;
    rl_stokes_split(n, np, p, &j0, &j1);
    CHECK(rl_stokes_part_fold(ss[p], carry + 6 * j0, NULL) == RL_OK, "fold of part %d", p);
    const double *up = out + 6 * n * (size_t)p, *wp = up + 3 * n;
    memcpy(u + 3 * j0, up + 3 * j0, 3 * (j1 - j0) * sizeof(double));
    memcpy(w + 3 * j0, wp + 3 * j0, 3 * (j1 - j0) * sizeof(double));
    rl_stokes_free(ss[p]);
    rl_pool_free(pools[p]);
  }
  free(carry);
  free(out);
  free(ss);
  free(pools);
}

static void test_parts(void) {
  const size_t sizes[] = {1, 3, 8, 33, 100, 513, 700, 1601};
  const int parts[] = {1, 2, 3, 5, 16, 20};
  for (size_t a = 0; a < sizeof sizes / sizeof *sizes; a++) {
    size_t n = sizes[a];
    double *buf = malloc(21 * n * sizeof(double));
    double *x = buf, *g = x + 3 * n, *m = g + 3 * n, *u1 = m + 3 * n, *w1 = u1 + 3 * n,
           *u = w1 + 3 * n, *w = u + 3 * n;
    for (size_t i = 0; i < 3 * n; i++) {
      x[i] = 0.1 * (double)(i / 3) + 0.3 * check_uniform();
      g[i] = check_uniform();
      m[i] = 0.1 * check_uniform();
    }
    rl_pool *pool = rl_pool_new();
    rl_stokes *s = rl_stokes_new(n, pool);
    rl_stokes_eval(s, n, x, g, m, 0.5, 8.9e-8, u1, w1, NULL);
    for (size_t b = 0; b < sizeof parts / sizeof *parts; b++)
      for (int t = 1; t <= 2; t++) {
        for (size_t i = 0; i < 3 * n; i++) u[i] = w[i] = NAN;
        emulate(n, parts[b], t, x, g, m, u, w);
        CHECK(memcmp(u, u1, 3 * n * sizeof(double)) == 0, "n=%zu, %d parts, %d threads: u", n,
              parts[b], t);
        CHECK(memcmp(w, w1, 3 * n * sizeof(double)) == 0, "n=%zu, %d parts, %d threads: w", n,
              parts[b], t);
      }
    CHECK(rl_stokes_part_rows(s, n, x, g, m, 0.5, 1, 2, 2, u, w, NULL) == RL_EINVAL,
          "part 2 of 2 refused");
    rl_stokes_free(s);
    rl_pool_free(pool);
    free(buf);
  }
}

/* A hook that splits the sums into 3 parts, as 3 ranks would. */
static int calls;
static int three_parts(void *ctx, rl_stokes *s, size_t n, const double *x, const double *g,
                       const double *m, double eps, double mu, double *u, double *w,
                       rl_err *err) {
  calls++;
  emulate(n, 3, 2, x, g, m, u, w);
  return RL_OK;
}

/* Four rods side by side, stepped with and without the hook. */
static void test_sim_hook(void) {
  rl_rod *rods[2][4];
  for (int h = 0; h < 2; h++) {
    for (int k = 0; k < 4; k++) {
      rods[h][k] = rl_rod_new_straight(40, 0.1, 0, NULL);
      double om[3] = {1, 0, RL_PI / 2}, *X = rl_rod_positions_mut(rods[h][k]);
      rl_rod_set_omega_const(rods[h][k], om, NULL);
      for (size_t i = 0; i < 40; i++) X[3 * i] += 1.5 * k;
    }
    rl_sim_params p = {8.9e-8, 0.5, 1e-7};
    rl_sim *sim = rl_sim_new(&p, rods[h], 4, NULL);
    if (h) rl_sim_set_sums_hook(sim, three_parts, NULL);
    rl_err e;
    CHECK(rl_sim_step(sim, 20, &e) == RL_OK, "%s", e.msg);
    rl_sim_free(sim);
  }
  CHECK(calls == 20, "the hook evaluated the sums %d times in 20 steps", calls);
  int same = 1;
  rl_rod *fresh = rl_rod_new_straight(40, 0.1, 0, NULL);
  for (int k = 0; k < 4; k++) {
    same &= memcmp(rl_rod_positions(rods[0][k]), rl_rod_positions(rods[1][k]),
                   3 * 40 * sizeof(double)) == 0;
    same &= memcmp(rl_rod_frames(rods[0][k]), rl_rod_frames(rods[1][k]),
                   9 * 40 * sizeof(double)) == 0;
  }
  int moved = memcmp(rl_rod_frames(rods[0][0]), rl_rod_frames(fresh), 9 * 40 * sizeof(double));
  rl_rod_free(fresh);
  CHECK(same, "the hooked sim's rods differ from the plain one's");
  CHECK(moved, "the rods did not move");
  for (int h = 0; h < 2; h++)
    for (int k = 0; k < 4; k++) rl_rod_free(rods[h][k]);
}

int main(void) {
  test_split();
  test_parts();
  test_sim_hook();
  return check_report("test_stokes_dist");
}
