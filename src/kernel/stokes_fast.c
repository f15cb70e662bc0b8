/*
** The stepper's Stokes sums (model.md, "Regularized kernels"): each pair is
** evaluated once for both nodes, on an SoA copy of the input, in fixed
** blocks shared by a persistent thread pool.
**
** Determinism: the nodes are cut into blocks of B nodes, B a function of n
** only. Tile (I,J), I < J, adds the pairs of blocks I and J to two private
** partial sums, P[I][J] (block I's targets) and P[J][I] (block J's); the
** diagonal tile (I,I) fills P[I][I] one-sidedly. Which thread runs a tile
** does not matter, and the final sum over J of P[I][J] runs in J order, so
** u and w are bit-identical for any thread count.
*/
#include "kernel/stokes.h"

#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <stdalign.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#if defined(__AVX512F__)
#include <immintrin.h>
#define VL 8
typedef __m512d vd;
static inline vd vset(double a) { return _mm512_set1_pd(a); }
static inline vd vload(const double *p) { return _mm512_load_pd(p); }
static inline void vstore(double *p, vd a) { _mm512_store_pd(p, a); }
static inline vd vadd(vd a, vd b) { return _mm512_add_pd(a, b); }
static inline vd vsub(vd a, vd b) { return _mm512_sub_pd(a, b); }
static inline vd vmul(vd a, vd b) { return _mm512_mul_pd(a, b); }
static inline vd vdiv(vd a, vd b) { return _mm512_div_pd(a, b); }
static inline vd vsqrt(vd a) { return _mm512_sqrt_pd(a); }
static inline vd vfma(vd a, vd b, vd c) { return _mm512_fmadd_pd(a, b, c); }  /* a b + c */
static inline vd vfnma(vd a, vd b, vd c) { return _mm512_fnmadd_pd(a, b, c); } /* c - a b */
static inline vd vfms(vd a, vd b, vd c) { return _mm512_fmsub_pd(a, b, c); }  /* a b - c */
static inline double vsum(vd a) { return _mm512_reduce_add_pd(a); }
#else
#include <math.h>
#define VL 1
typedef double vd;
static inline vd vset(double a) { return a; }
static inline vd vload(const double *p) { return *p; }
static inline void vstore(double *p, vd a) { *p = a; }
static inline vd vadd(vd a, vd b) { return a + b; }
static inline vd vsub(vd a, vd b) { return a - b; }
static inline vd vmul(vd a, vd b) { return a * b; }
static inline vd vdiv(vd a, vd b) { return a / b; }
static inline vd vsqrt(vd a) { return sqrt(a); }
static inline vd vfma(vd a, vd b, vd c) { return a * b + c; }
static inline vd vfnma(vd a, vd b, vd c) { return c - a * b; }
static inline vd vfms(vd a, vd b, vd c) { return a * b - c; }
static inline double vsum(vd a) { return a; }
#endif

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
static inline void cpu_relax(void) { _mm_pause(); }
#else
static inline void cpu_relax(void) {}
#endif

#define RL_8PI (8.0 * 3.14159265358979323846)
#define ALIGN 64
#define NBMAX 16            /* at most NBMAX blocks */
#define SPIN_NS 200000      /* an idle worker spins this long, then sleeps */

enum { X, Y, Z, GX, GY, GZ, MX, MY, MZ, NFIELD };  /* SoA fields */
enum { UX, UY, UZ, WX, WY, WZ, NOUT };              /* partial sums */

/* Padded node count and block size: functions of n only. */
static size_t padded(size_t n) { return (n + VL - 1) / VL * VL; }

static size_t block_size(size_t n) {
  size_t b = (n + NBMAX - 1) / NBMAX;
  b = (b + VL - 1) / VL * VL;
  return b < 16 ? 16 : b;
}

struct rl_stokes {
  size_t nmax, cap;   /* cap: padded nmax */
  size_t stride;      /* of a row of P: the block size at nmax, the largest */
  double *soa;        /* NFIELD arrays of cap */
  double *part;       /* P[I][J]: NOUT rows of bmax, for NBMAX^2 tiles */
  int nthreads;
  pthread_t *workers; /* nthreads - 1 */
  pthread_mutex_t mtx;
  pthread_cond_t wake;
  /* The job: set by rl_stokes_eval before gen is bumped. */
  size_t n, npad, bs, nb, ntiles;
  double eps, mu;
  double *u, *w;
  alignas(ALIGN) atomic_uint gen; /* bumped once per job */
  atomic_int quit;
  unsigned gen_start; /* gen when the workers were started */
  atomic_int sleeping;
  alignas(ALIGN) atomic_size_t next_tile;
  alignas(ALIGN) atomic_size_t tiles_done;
  alignas(ALIGN) atomic_size_t next_block;
  alignas(ALIGN) atomic_int workers_done;
};

/* The radial kernels, prescaled: H1, H2, Q/2, D1/4, D2/4 (model.md). */
typedef struct kern {
  vd h1, h2, qh, d1q, d2q;
} kern;

static inline kern kernels(vd r2, vd e2, double e2s) {
  kern k;
  vd R2 = vadd(r2, e2);
  vd R = vsqrt(R2);
  vd R4 = vmul(R2, R2);
  vd c7 = vdiv(vset(1.0 / RL_8PI), vmul(vmul(R4, R2), R));  /* 1/(8 pi R^7) */
  vd c5 = vmul(c7, R2), c3 = vmul(c5, R2);
  k.h2 = c3;                                                 /* H2 */
  k.h1 = vmul(vadd(r2, vset(2.0 * e2s)), c3);                /* H1 */
  k.qh = vmul(vadd(r2, vset(2.5 * e2s)), c5);                /* Q/2 */
  /* D1/4 = (10 e^4 - 7 e^2 r^2 - 2 r^4)/(4 8pi R^7) */
  k.d1q = vmul(vfma(vfnma(vset(0.5), r2, vset(-1.75 * e2s)), r2,
                    vset(2.5 * e2s * e2s)), c7);
  k.d2q = vmul(vfma(vset(1.5), r2, vset(5.25 * e2s)), c7);  /* D2/4 */
  return k;
}

/* Row c of partial sum P[I][J]. */
static double *part_row(const rl_stokes *s, size_t I, size_t J, int c) {
  return s->part + ((I * s->nb + J) * NOUT + (size_t)c) * s->stride;
}

/*
** Tile I < J: every pair (i in I, j in J) once. With r = x_i - x_j the
** source j gives i the terms of model.md; source i gives j the same terms
** with r -> -r, which flips the sign of the odd ones (the cross products).
*/
static void tile_sym(const rl_stokes *s, size_t I, size_t J) {
  const size_t cap = s->cap, bs = s->bs;
  const double *f = s->soa;
  const size_t i0 = I * bs, i1 = i0 + bs;  /* I < J: block I is full */
  const size_t j0 = J * bs, j1 = j0 + bs < s->npad ? j0 + bs : s->npad;
  const double e2s = s->eps * s->eps;
  const vd e2 = vset(e2s);
  double *pi[NOUT], *pj[NOUT];
  for (int c = 0; c < NOUT; c++) {
    pi[c] = part_row(s, I, J, c);
    pj[c] = part_row(s, J, I, c);
    memset(pj[c], 0, (j1 - j0) * sizeof(double));
  }
  for (size_t i = i0; i < i1; i++) {
    const vd xi = vset(f[X * cap + i]), yi = vset(f[Y * cap + i]),
             zi = vset(f[Z * cap + i]);
    const vd gix = vset(f[GX * cap + i]), giy = vset(f[GY * cap + i]),
             giz = vset(f[GZ * cap + i]);
    const vd mix = vset(f[MX * cap + i]), miy = vset(f[MY * cap + i]),
             miz = vset(f[MZ * cap + i]);
    vd aux = vset(0), auy = aux, auz = aux, awx = aux, awy = aux, awz = aux;
    for (size_t j = j0; j < j1; j += VL) {
      const size_t l = j - j0;
      vd rx = vsub(xi, vload(f + X * cap + j));
      vd ry = vsub(yi, vload(f + Y * cap + j));
      vd rz = vsub(zi, vload(f + Z * cap + j));
      vd r2 = vfma(rz, rz, vfma(ry, ry, vmul(rx, rx)));
      kern k = kernels(r2, e2, e2s);
      vd gjx = vload(f + GX * cap + j), gjy = vload(f + GY * cap + j),
         gjz = vload(f + GZ * cap + j);
      vd mjx = vload(f + MX * cap + j), mjy = vload(f + MY * cap + j),
         mjz = vload(f + MZ * cap + j);
      /* Source j at target i. */
      vd t = vmul(vfma(gjz, rz, vfma(gjy, ry, vmul(gjx, rx))), k.h2);  /* (g.r) H2 */
      vd p = vmul(vfma(mjz, rz, vfma(mjy, ry, vmul(mjx, rx))), k.d2q); /* (m.r) D2/4 */
      vd cx = vfms(mjy, rz, vmul(mjz, ry));                            /* m x r */
      vd cy = vfms(mjz, rx, vmul(mjx, rz));
      vd cz = vfms(mjx, ry, vmul(mjy, rx));
      aux = vfma(cx, k.qh, vfma(rx, t, vfma(gjx, k.h1, aux)));
      auy = vfma(cy, k.qh, vfma(ry, t, vfma(gjy, k.h1, auy)));
      auz = vfma(cz, k.qh, vfma(rz, t, vfma(gjz, k.h1, auz)));
      cx = vfms(gjy, rz, vmul(gjz, ry));                               /* g x r */
      cy = vfms(gjz, rx, vmul(gjx, rz));
      cz = vfms(gjx, ry, vmul(gjy, rx));
      awx = vfma(rx, p, vfma(mjx, k.d1q, vfma(cx, k.qh, awx)));
      awy = vfma(ry, p, vfma(mjy, k.d1q, vfma(cy, k.qh, awy)));
      awz = vfma(rz, p, vfma(mjz, k.d1q, vfma(cz, k.qh, awz)));
      /* Source i at target j: r -> -r. */
      t = vmul(vfma(giz, rz, vfma(giy, ry, vmul(gix, rx))), k.h2);
      p = vmul(vfma(miz, rz, vfma(miy, ry, vmul(mix, rx))), k.d2q);
      cx = vfms(miy, rz, vmul(miz, ry));
      cy = vfms(miz, rx, vmul(mix, rz));
      cz = vfms(mix, ry, vmul(miy, rx));
      vstore(pj[UX] + l, vfnma(cx, k.qh, vfma(rx, t, vfma(gix, k.h1, vload(pj[UX] + l)))));
      vstore(pj[UY] + l, vfnma(cy, k.qh, vfma(ry, t, vfma(giy, k.h1, vload(pj[UY] + l)))));
      vstore(pj[UZ] + l, vfnma(cz, k.qh, vfma(rz, t, vfma(giz, k.h1, vload(pj[UZ] + l)))));
      cx = vfms(giy, rz, vmul(giz, ry));
      cy = vfms(giz, rx, vmul(gix, rz));
      cz = vfms(gix, ry, vmul(giy, rx));
      vstore(pj[WX] + l, vfma(rx, p, vfma(mix, k.d1q, vfnma(cx, k.qh, vload(pj[WX] + l)))));
      vstore(pj[WY] + l, vfma(ry, p, vfma(miy, k.d1q, vfnma(cy, k.qh, vload(pj[WY] + l)))));
      vstore(pj[WZ] + l, vfma(rz, p, vfma(miz, k.d1q, vfnma(cz, k.qh, vload(pj[WZ] + l)))));
    }
    const size_t l = i - i0;
    pi[UX][l] = vsum(aux);
    pi[UY][l] = vsum(auy);
    pi[UZ][l] = vsum(auz);
    pi[WX][l] = vsum(awx);
    pi[WY][l] = vsum(awy);
    pi[WZ][l] = vsum(awz);
  }
}

/* Tile (I,I): every ordered pair of block I, self term included. */
static void tile_diag(const rl_stokes *s, size_t I) {
  const size_t cap = s->cap, bs = s->bs;
  const double *f = s->soa;
  const size_t i0 = I * bs, i1 = i0 + bs < s->n ? i0 + bs : s->n;
  const size_t j1 = i0 + bs < s->npad ? i0 + bs : s->npad;
  const double e2s = s->eps * s->eps;
  const vd e2 = vset(e2s);
  double *pi[NOUT];
  for (int c = 0; c < NOUT; c++) pi[c] = part_row(s, I, I, c);
  for (size_t i = i0; i < i1; i++) {
    const vd xi = vset(f[X * cap + i]), yi = vset(f[Y * cap + i]),
             zi = vset(f[Z * cap + i]);
    vd aux = vset(0), auy = aux, auz = aux, awx = aux, awy = aux, awz = aux;
    for (size_t j = i0; j < j1; j += VL) {
      vd rx = vsub(xi, vload(f + X * cap + j));
      vd ry = vsub(yi, vload(f + Y * cap + j));
      vd rz = vsub(zi, vload(f + Z * cap + j));
      vd r2 = vfma(rz, rz, vfma(ry, ry, vmul(rx, rx)));
      kern k = kernels(r2, e2, e2s);
      vd gjx = vload(f + GX * cap + j), gjy = vload(f + GY * cap + j),
         gjz = vload(f + GZ * cap + j);
      vd mjx = vload(f + MX * cap + j), mjy = vload(f + MY * cap + j),
         mjz = vload(f + MZ * cap + j);
      vd t = vmul(vfma(gjz, rz, vfma(gjy, ry, vmul(gjx, rx))), k.h2);
      vd p = vmul(vfma(mjz, rz, vfma(mjy, ry, vmul(mjx, rx))), k.d2q);
      vd cx = vfms(mjy, rz, vmul(mjz, ry));
      vd cy = vfms(mjz, rx, vmul(mjx, rz));
      vd cz = vfms(mjx, ry, vmul(mjy, rx));
      aux = vfma(cx, k.qh, vfma(rx, t, vfma(gjx, k.h1, aux)));
      auy = vfma(cy, k.qh, vfma(ry, t, vfma(gjy, k.h1, auy)));
      auz = vfma(cz, k.qh, vfma(rz, t, vfma(gjz, k.h1, auz)));
      cx = vfms(gjy, rz, vmul(gjz, ry));
      cy = vfms(gjz, rx, vmul(gjx, rz));
      cz = vfms(gjx, ry, vmul(gjy, rx));
      awx = vfma(rx, p, vfma(mjx, k.d1q, vfma(cx, k.qh, awx)));
      awy = vfma(ry, p, vfma(mjy, k.d1q, vfma(cy, k.qh, awy)));
      awz = vfma(rz, p, vfma(mjz, k.d1q, vfma(cz, k.qh, awz)));
    }
    const size_t l = i - i0;
    pi[UX][l] = vsum(aux);
    pi[UY][l] = vsum(auy);
    pi[UZ][l] = vsum(auz);
    pi[WX][l] = vsum(awx);
    pi[WY][l] = vsum(awy);
    pi[WZ][l] = vsum(awz);
  }
}

/* Tile t of the job: first the nb diagonal tiles, then I < J row by row. */
static void run_tile(const rl_stokes *s, size_t t) {
  if (t < s->nb) {
    tile_diag(s, t);
    return;
  }
  t -= s->nb;
  size_t I = 0, row = s->nb - 1;
  while (t >= row) {
    t -= row;
    I++;
    row--;
  }
  tile_sym(s, I, I + 1 + t);
}

/* u, w of block I's nodes: the sum over J of P[I][J] in J order. */
static void reduce_block(const rl_stokes *s, size_t I) {
  const size_t i0 = I * s->bs, i1 = i0 + s->bs < s->n ? i0 + s->bs : s->n;
  const double mu = s->mu;
  for (int c = 0; c < NOUT; c++) {
    double *out = c < WX ? s->u + c : s->w + (c - WX);
    for (size_t i = i0; i < i1; i++) {
      double sum = 0;
      for (size_t J = 0; J < s->nb; J++) sum += part_row(s, I, J, c)[i - i0];
      out[3 * i] = sum / mu;
    }
  }
}

/* One participant's share of the job: tiles, then (after all tiles) blocks. */
static void run_job(rl_stokes *s) {
  size_t t;
  while ((t = atomic_fetch_add_explicit(&s->next_tile, 1, memory_order_relaxed)) <
         s->ntiles) {
    run_tile(s, t);
    atomic_fetch_add_explicit(&s->tiles_done, 1, memory_order_release);
  }
  while (atomic_load_explicit(&s->tiles_done, memory_order_acquire) < s->ntiles)
    cpu_relax();
  size_t I;
  while ((I = atomic_fetch_add_explicit(&s->next_block, 1, memory_order_relaxed)) <
         s->nb)
    reduce_block(s, I);
}

static long long now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (long long)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

/* Wait for a job newer than seen: spin for SPIN_NS, then sleep on wake. */
static unsigned wait_job(rl_stokes *s, unsigned seen) {
  long long t0 = now_ns();
  for (unsigned k = 1;; k++) {
    unsigned g = atomic_load_explicit(&s->gen, memory_order_acquire);
    if (g != seen || atomic_load(&s->quit)) return g;
    cpu_relax();
    if (k % 256 == 0 && now_ns() - t0 > SPIN_NS) break;
  }
  pthread_mutex_lock(&s->mtx);
  atomic_fetch_add(&s->sleeping, 1);
  unsigned g;
  while ((g = atomic_load(&s->gen)) == seen && !atomic_load(&s->quit))
    pthread_cond_wait(&s->wake, &s->mtx);
  atomic_fetch_sub(&s->sleeping, 1);
  pthread_mutex_unlock(&s->mtx);
  return g;
}

static void *worker_main(void *arg) {
  rl_stokes *s = arg;
  unsigned seen = s->gen_start;
  for (;;) {
    seen = wait_job(s, seen);
    if (atomic_load(&s->quit)) return NULL;
    run_job(s);
    atomic_fetch_add_explicit(&s->workers_done, 1, memory_order_release);
  }
}

static void stop_workers(rl_stokes *s) {
  if (!s->workers) return;
  atomic_store(&s->quit, 1);
  pthread_mutex_lock(&s->mtx);
  pthread_cond_broadcast(&s->wake);
  pthread_mutex_unlock(&s->mtx);
  for (int t = 0; t < s->nthreads - 1; t++) pthread_join(s->workers[t], NULL);
  free(s->workers);
  s->workers = NULL;
  s->nthreads = 1;
  atomic_store(&s->quit, 0);
}

static void *alloc_aligned(size_t bytes) {
  return aligned_alloc(ALIGN, (bytes + ALIGN - 1) / ALIGN * ALIGN);
}

rl_stokes *rl_stokes_new(size_t nmax) {
  if (nmax < 1) return NULL;
  rl_stokes *s = alloc_aligned(sizeof *s);
  if (!s) return NULL;
  memset(s, 0, sizeof *s);
  s->nmax = nmax;
  s->cap = padded(nmax);
  s->nthreads = 1;
  s->soa = alloc_aligned(NFIELD * s->cap * sizeof(double));
  s->stride = block_size(nmax);
  s->part = alloc_aligned((size_t)NBMAX * NBMAX * NOUT * s->stride * sizeof(double));
  if (!s->soa || !s->part || pthread_mutex_init(&s->mtx, NULL)) {
    free(s->soa);
    free(s->part);
    free(s);
    return NULL;
  }
  if (pthread_cond_init(&s->wake, NULL)) {
    pthread_mutex_destroy(&s->mtx);
    free(s->soa);
    free(s->part);
    free(s);
    return NULL;
  }
  /* Padding nodes carry no force or torque: they add exact zeros. */
  memset(s->soa, 0, NFIELD * s->cap * sizeof(double));
  atomic_init(&s->gen, 0);
  atomic_init(&s->quit, 0);
  atomic_init(&s->sleeping, 0);
  atomic_init(&s->next_tile, 0);
  atomic_init(&s->tiles_done, 0);
  atomic_init(&s->next_block, 0);
  atomic_init(&s->workers_done, 0);
  return s;
}

void rl_stokes_free(rl_stokes *s) {
  if (!s) return;
  stop_workers(s);
  pthread_cond_destroy(&s->wake);
  pthread_mutex_destroy(&s->mtx);
  free(s->soa);
  free(s->part);
  free(s);
}

int rl_stokes_set_threads(rl_stokes *s, int nthreads) {
  if (nthreads < 1) return -1;
  if (nthreads == s->nthreads) return 0;
  stop_workers(s);
  if (nthreads == 1) return 0;
  s->workers = malloc((size_t)(nthreads - 1) * sizeof *s->workers);
  if (!s->workers) return -1;
  s->gen_start = atomic_load(&s->gen);
  for (int t = 0; t < nthreads - 1; t++) {
    if (pthread_create(&s->workers[t], NULL, worker_main, s)) {
      s->nthreads = t + 1; /* stop the ones that started */
      stop_workers(s);
      return -1;
    }
  }
  s->nthreads = nthreads;
  return 0;
}

int rl_stokes_threads(const rl_stokes *s) { return s->nthreads; }

int rl_stokes_eval(rl_stokes *s, size_t n, const double *x, const double *g,
                   const double *m, double eps, double mu, double *u, double *w) {
  if (n > s->nmax || n < 1) return -1;
  const size_t cap = s->cap, npad = padded(n);
  double *f = s->soa;
  for (size_t i = 0; i < n; i++)
    for (int c = 0; c < 3; c++) {
      f[(X + c) * cap + i] = x[3 * i + c];
      f[(GX + c) * cap + i] = g[3 * i + c];
      f[(MX + c) * cap + i] = m[3 * i + c];
    }
  for (int c = 0; c < NFIELD; c++) memset(f + c * cap + n, 0, (npad - n) * sizeof(double));
  s->n = n;
  s->npad = npad;
  s->bs = block_size(n);
  s->nb = (npad + s->bs - 1) / s->bs;
  s->ntiles = s->nb * (s->nb + 1) / 2;
  s->eps = eps;
  s->mu = mu;
  s->u = u;
  s->w = w;
  atomic_store_explicit(&s->next_tile, 0, memory_order_relaxed);
  atomic_store_explicit(&s->tiles_done, 0, memory_order_relaxed);
  atomic_store_explicit(&s->next_block, 0, memory_order_relaxed);
  atomic_store_explicit(&s->workers_done, 0, memory_order_relaxed);
  const int nworkers = s->nthreads - 1;
  if (nworkers > 0) {
    atomic_fetch_add(&s->gen, 1); /* seq_cst: pairs with sleeping in wait_job */
    if (atomic_load(&s->sleeping) > 0) {
      pthread_mutex_lock(&s->mtx);
      pthread_cond_broadcast(&s->wake);
      pthread_mutex_unlock(&s->mtx);
    }
  }
  run_job(s);
  for (unsigned k = 1;
       atomic_load_explicit(&s->workers_done, memory_order_acquire) < nworkers; k++) {
    cpu_relax();
    if (k % 4096 == 0) sched_yield(); /* a worker was descheduled */
  }
  return 0;
}
