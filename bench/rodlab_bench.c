/*
** rodlab-bench: the Stokes sums and the full step, timed against the plain
** reference loop (rl_stokes_reference) in the same run, so the ratios hold
** on a noisy machine. Every figure is the median of repeated timings.
** Usage: rodlab-bench [quick]
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <immintrin.h>

#include "kernel/stokes.h"
#include "kernel/stokes_fast.h"
#include "rod/rod.h"
#include "step/run.h"
#include "step/sim.h"
#include "util/pool.h"
#include "util/vec3.h"
#define MU 8.9e-8
#define EPS 0.5
#define DT 1e-7
#define DS 0.1

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CPU time of this thread: the peak loops below are not slowed by being
   descheduled on a shared machine. */
static double cpu_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double median(double *t, int n) {
  qsort(t, (size_t)n, sizeof *t, cmp_double);
  return n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]);
}

/* Repetitions so that one timing lasts about target seconds. */
static long reps_for(double seconds_each, double target) {
  long r = (long)(target / seconds_each);
  return r < 1 ? 1 : r;
}

/* The rod of the benchmark: straight, Omega = (1, 0, pi/2), Table 4.2. */
static rl_rod *bench_rod(size_t n) {
  rl_rod *rod = rl_rod_new_straight(n, DS, 0, NULL);
  double om[3] = {1, 0, RL_PI / 2};
  if (rod) rl_rod_set_omega_const(rod, om, NULL);
  return rod;
}

/* A sim of the rod: the fast sums on threads, or for threads = 0 the plain
   reference loop, the baseline. */
static rl_sim *bench_sim(rl_rod **rod, int threads) {
  rl_sim_params p = {MU, EPS, DT};
  rl_sim *sim = *rod ? rl_sim_new(&p, rod, 1, NULL) : NULL;
  if (sim && rl_sim_set_threads(sim, threads > 0 ? threads : 1, NULL)) {
    rl_sim_free(sim);
    return NULL;
  }
  if (sim && threads == 0) rl_sim_set_sums(sim, RL_SUMS_REFERENCE);
  return sim;
}

/* A state a few steps into the run: non-trivial g, m, x. */
typedef struct state {
  size_t n;
  double *x, *g, *m, *u, *w;
} state;

static int state_init(state *st, size_t n) {
  rl_rod *rod = bench_rod(n);
  rl_sim *sim = bench_sim(&rod, 1);
  st->n = n;
  st->x = malloc(15 * n * sizeof(double));
  if (!sim || !st->x || rl_sim_step(sim, 20, NULL)) {
    rl_sim_free(sim);
    rl_rod_free(rod);
    return -1;
  }
  st->g = st->x + 3 * n;
  st->m = st->g + 3 * n;
  st->u = st->m + 3 * n;
  st->w = st->u + 3 * n;
  memcpy(st->x, rl_rod_positions(rod), 3 * n * sizeof(double));
  rl_rod_forces(rod, rl_sim_time(sim), st->g, st->m, NULL, NULL);
  rl_sim_free(sim);
  rl_rod_free(rod);
  return 0;
}

#define NTIME 15

/* Median seconds per call of rl_stokes_reference. */
static double time_reference(const state *st, double target) {
  double t[NTIME];
  double t0 = now();
  rl_stokes_reference(st->n, st->x, st->g, st->m, EPS, MU, st->u, st->w);
  long reps = reps_for(now() - t0, target);
  for (int k = 0; k < NTIME; k++) {
    t0 = now();
    for (long r = 0; r < reps; r++)
      rl_stokes_reference(st->n, st->x, st->g, st->m, EPS, MU, st->u, st->w);
    t[k] = (now() - t0) / (double)reps;
  }
  return median(t, NTIME);
}

/* Median seconds per call of rl_stokes_eval with the given threads. */
static double time_fast(const state *st, int threads, double target) {
  rl_pool *pool = rl_pool_new();
  rl_stokes *s = pool ? rl_stokes_new(st->n, pool) : NULL;
  double t[NTIME], res = NAN;
  if (!s || rl_pool_set_threads(pool, threads, NULL)) goto done;
  double t0 = now();
  rl_stokes_eval(s, st->n, st->x, st->g, st->m, EPS, MU, st->u, st->w, NULL);
  long reps = reps_for(now() - t0, target);
  for (int k = 0; k < NTIME; k++) {
    t0 = now();
    for (long r = 0; r < reps; r++)
      rl_stokes_eval(s, st->n, st->x, st->g, st->m, EPS, MU, st->u, st->w, NULL);
    t[k] = (now() - t0) / (double)reps;
  }
  res = median(t, NTIME);
done:
  rl_stokes_free(s);
  rl_pool_free(pool);
  return res;
}

static void empty_task(void *ctx, size_t k) { (void)ctx, (void)k; }

/* Median seconds of one pool job of two empty tasks: the fixed cost of
   sharing a step's work between threads. */
static double time_pool(int threads) {
  rl_pool *pool = rl_pool_new();
  if (!pool || rl_pool_set_threads(pool, threads, NULL)) {
    rl_pool_free(pool);
    return NAN;
  }
  double t[NTIME];
  const long reps = 20000;
  for (int k = 0; k < NTIME; k++) {
    double t0 = now();
    for (long r = 0; r < reps; r++) rl_pool_run(pool, 2, empty_task, NULL, NULL);
    t[k] = (now() - t0) / (double)reps;
  }
  rl_pool_free(pool);
  return median(t, NTIME);
}

/* Median seconds per step: the sim with the given threads, or threads = 0
   for the baseline (the reference sums). */
static double time_step(size_t n, int threads, double target) {
  rl_rod *rod = bench_rod(n);
  rl_sim *sim = bench_sim(&rod, threads);
  double t[NTIME], res = NAN;
  if (!sim) goto done;
  double t0 = now();
  if (rl_sim_step(sim, 10, NULL)) goto done;
  long reps = reps_for((now() - t0) / 10, target);
  for (int k = 0; k < NTIME; k++) {
    t0 = now();
    if (rl_sim_step(sim, reps, NULL)) goto done;
    t[k] = (now() - t0) / (double)reps;
  }
  res = median(t, NTIME);
done:
  rl_sim_free(sim);
  rl_rod_free(rod);
  return res;
}

/* Steps of the Table 4.3 standard case until the energy is <= 1e-2, and the
   wall time; threads = 0 runs the baseline. */
static double time_relax(int threads, long *steps) {
  rl_rod *rod = bench_rod(100);
  rl_sim *sim = bench_sim(&rod, threads);
  rl_run_opts o;
  rl_run_opts_init(&o);
  o.steps = 100000;
  o.energy_stop = 1;
  o.energy_below = 1e-2;
  rl_run_result r;
  double res = NAN;
  if (sim && rl_run(sim, &o, &r, NULL) == RL_OK && strcmp(r.reason, "energy_below") == 0) {
    res = r.wall;
    *steps = r.steps;
  }
  rl_sim_free(sim);
  rl_rod_free(rod);
  return res;
}

/*
** Peak: 8 independent chains of AVX-512 FMAs on one core (flops/s), and one
** dependent chain, whose rate times the FMA latency (4 cycles on Zen 4/5)
** gives the clock. Timed in thread CPU time. Compiled for AVX-512 whatever
** the build's target, run only on a CPU that has it (NAN otherwise).
*/
__attribute__((target("avx512f"))) static void peak_avx512(double *flops_per_s,
                                                          double *clock_hz) {
  const long iters = 20000000;
  __m512d a[8], b = _mm512_set1_pd(0.999999), c = _mm512_set1_pd(1e-7);
  double t[5];
  for (int k = 0; k < 5; k++) {
    for (int j = 0; j < 8; j++) a[j] = _mm512_set1_pd(1.0 + j);
    double t0 = cpu_now();
    for (long i = 0; i < iters; i++)
      for (int j = 0; j < 8; j++) a[j] = _mm512_fmadd_pd(a[j], b, c);
    t[k] = cpu_now() - t0;
    volatile double sink = _mm512_reduce_add_pd(a[0]);
    (void)sink;
  }
  *flops_per_s = (double)iters * 8 * 16 / median(t, 5);
  for (int k = 0; k < 5; k++) {
    __m512d x = _mm512_set1_pd(1.0);
    double t0 = cpu_now();
    for (long i = 0; i < iters; i++) x = _mm512_fmadd_pd(x, b, c);
    t[k] = cpu_now() - t0;
    volatile double sink = _mm512_reduce_add_pd(x);
    (void)sink;
  }
  *clock_hz = 4.0 * (double)iters / median(t, 5);
}

static void measure_peak(double *flops_per_s, double *clock_hz) {
  *flops_per_s = *clock_hz = NAN;
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) peak_avx512(flops_per_s, clock_hz);
}

int main(int argc, char **argv) {
  int quick = argc > 1 && strcmp(argv[1], "quick") == 0;
  double target = quick ? 0.002 : 0.02; /* seconds per timing */
  const size_t sizes[] = {100, 150, 250, 1000, 2000};
  const size_t nsizes = quick ? 2 : sizeof sizes / sizeof *sizes;
  double peak1, clock;
  measure_peak(&peak1, &clock);
  printf("peak: one core %.1f GFLOP/s (8 chains of AVX-512 FMA), clock %.2f GHz "
         "(dependent FMA chain x 4 cycles); 2 cores %.1f GFLOP/s\n",
         1e-9 * peak1, 1e-9 * clock, 2e-9 * peak1);
  printf("flops per pair: %d symmetric (both nodes), %d one-sided\n",
         RL_STOKES_FLOPS_SYM, RL_STOKES_FLOPS_ONE);
  printf("pool job of two empty tasks: %.3f us on 1 thread, %.3f us on 2\n",
         1e6 * time_pool(1), 1e6 * time_pool(2));
  printf("\nkernel: u and w at all M nodes; ns per pair = time / M^2; 1t, 2t: threads\n");
  printf("%6s %11s %10s %10s %9s %9s %9s %7s %7s %8s %8s\n", "M", "ref ns/pair",
         "1t ns/pair", "2t ns/pair", "ref us", "1t us", "2t us", "ref/1t", "ref/2t",
         "1t GF/s", "2t GF/s");
  for (size_t a = 0; a < nsizes; a++) {
    size_t n = sizes[a];
    state st;
    if (state_init(&st, n)) {
      fprintf(stderr, "rodlab-bench: cannot set up M = %zu\n", n);
      return 1;
    }
    double tr = time_reference(&st, target);
    double t1 = time_fast(&st, 1, target), t2 = time_fast(&st, 2, target);
    double pairs = (double)n * (double)n;
    printf("%6zu %11.3f %10.3f %10.3f %9.2f %9.2f %9.2f %7.1f %7.1f %8.1f %8.1f\n", n,
           1e9 * tr / pairs, 1e9 * t1 / pairs, 1e9 * t2 / pairs, 1e6 * tr, 1e6 * t1,
           1e6 * t2, tr / t1, tr / t2, 1e-9 * rl_stokes_flops(n) / t1,
           1e-9 * rl_stokes_flops(n) / t2);
    free(st.x);
  }
  printf("\nfull step (forces, sums, update): straight rod, Omega = (1, 0, pi/2), "
         "mu %g, eps %g, dt %g\n", MU, EPS, DT);
  printf("%6s %10s %10s %10s %7s %7s %8s\n", "M", "ref us", "1t us", "2t us", "ref/1t",
         "ref/2t", "2t scale");
  for (size_t a = 0; a < nsizes; a++) {
    size_t n = sizes[a];
    double tr = time_step(n, 0, target);
    double t1 = time_step(n, 1, target), t2 = time_step(n, 2, target);
    printf("%6zu %10.2f %10.2f %10.2f %7.1f %7.1f %8.2f\n", n, 1e6 * tr, 1e6 * t1,
           1e6 * t2, tr / t1, tr / t2, t1 / t2);
  }
  if (!quick) {
    printf("\nTable 4.3 standard case (M = 100) until E <= 1e-2 (thesis units):\n");
    const int modes[] = {0, 1, 2};
    for (int k = 0; k < 3; k++) {
      long steps = 0;
      double t = time_relax(modes[k], &steps);
      printf("  %-22s %6ld steps %9.3f s\n",
             modes[k] ? (modes[k] == 1 ? "sim, 1 thread" : "sim, 2 threads")
                      : "baseline (reference)", steps, t);
    }
  }
  return 0;
}
