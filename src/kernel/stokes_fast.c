/*
** The stepper's Stokes sums (docs/model.md M16-M18): each pair is
** evaluated once for both nodes, on an SoA copy of the input, by a
** persistent thread pool.
**
** Determinism: the nodes are cut into row blocks of B nodes, B a function
** of n only. Row task I takes each target i of block I against every
** source j from i's own group of VL nodes on: within the group one-sidedly
** (i's terms only), beyond it symmetrically, adding j's terms to the row's
** own partial sum P[I][j]. The final sum over I of P[I][j] runs in I order,
** and which thread runs a row does not matter, so u and w are bit-identical
** for any thread count. Split into parts (consecutive row blocks, e.g.
** one per MPI rank), the same sum runs in the same order: each part folds
** its rows onto the carry of the parts before it.
*/
#include "kernel/stokes_fast.h"
#include "util/vec3.h"

#include <stdalign.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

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

#define RL_8PI (8.0 * RL_PI)
#define ALIGN 64
#define NBMAX 16            /* at most NBMAX row blocks */
#define BMIN 32             /* at least BMIN nodes a block: fewer partial sums
                               to pass between cores (measured: 2 threads at
                               M = 100 take 15 us with 32, 21 us with 8) */
#define NRED 4              /* reduction tasks: few, each claim costs a cache miss */

enum { X, Y, Z, GX, GY, GZ, MX, MY, MZ, NFIELD };  /* SoA fields */
enum { UX, UY, UZ, WX, WY, WZ, NOUT };              /* partial sums */

/* Padded node count and row block size: functions of n only. */
static size_t padded(size_t n) { return (n + VL - 1) / VL * VL; }

static size_t block_size(size_t n) {
  size_t b = (n + NBMAX - 1) / NBMAX;
  b = (b + VL - 1) / VL * VL;
  return b < BMIN ? BMIN : b;
}

/*
** Counted from the loop bodies below (FMA = 2): r 3, r^2 5, kernels 20,
** r Q/2 3; one side ((g.r) H2 and (m.r) D2/4 6 each, six components of four
** FMAs 48) 60. A symmetric pair does both sides: 151; a one-sided one 91.
*/
double rl_stokes_flops(size_t n) {
  double sym = 0;
  const size_t npad = padded(n);
  for (size_t i = 0; i < n; i++) sym += (double)(npad - (i / VL + 1) * VL);
  return RL_STOKES_FLOPS_SYM * sym + RL_STOKES_FLOPS_ONE * (double)(n * VL);
}

struct rl_stokes {
  size_t nmax, cap;   /* cap: padded nmax */
  double *soa;        /* NFIELD arrays of cap */
  double *part;       /* P[I]: NOUT arrays of cap for each of NBMAX rows */
  rl_pool *pool;      /* borrowed */
  /* The job of one evaluation: nb row tasks, then the reductions, which
     wait for every row (the pool claims tasks in order). */
  size_t n, npad, bs, nb;
  double eps, mu;
  double *u, *w;
  size_t b0, b1;      /* a part's blocks (rl_stokes_part_rows) */
  double *carry;      /* and its carry (rl_stokes_part_fold) */
  alignas(ALIGN) atomic_size_t rows_done;
};

/* The radial kernels (docs/model.md M11-M15), prescaled: H1, H2, D1/4, D2/4, and r Q/2. */
typedef struct kern {
  vd h1, h2, d1q, d2q, qx, qy, qz;
} kern;

static inline kern kernels(vd rx, vd ry, vd rz, vd r2, double e2s) {
  kern k;
  vd R2 = vadd(r2, vset(e2s));
  vd R = vsqrt(R2);
  vd R4 = vmul(R2, R2);
  vd c7 = vdiv(vset(1.0 / RL_8PI), vmul(vmul(R4, R2), R));  /* 1/(8 pi R^7) */
  vd c5 = vmul(c7, R2), c3 = vmul(c5, R2);
  k.h2 = c3;                                                 /* H2 */
  k.h1 = vmul(vadd(r2, vset(2.0 * e2s)), c3);                /* H1 */
  vd qh = vmul(vadd(r2, vset(2.5 * e2s)), c5);               /* Q/2 */
  /* D1/4 = (10 e^4 - 7 e^2 r^2 - 2 r^4)/(4 8pi R^7) */
  k.d1q = vmul(vfma(vfnma(vset(0.5), r2, vset(-1.75 * e2s)), r2,
                    vset(2.5 * e2s * e2s)), c7);
  k.d2q = vmul(vfma(vset(1.5), r2, vset(5.25 * e2s)), c7);  /* D2/4 */
  k.qx = vmul(rx, qh);
  k.qy = vmul(ry, qh);
  k.qz = vmul(rz, qh);
  return k;
}

/*
** Add to a the terms a source (g, m) gives a target at r from it:
**   u += g H1 + (g.r) r H2 + m x (r Q/2),  w += g x (r Q/2) + m D1/4 + (m.r) r D2/4.
** FP, FN are vfma, vfnma; swapped, they flip the cross products: the same
** pair seen from the other end, r -> -r.
*/
#define ADD_TERMS(a, gx, gy, gz, mx, my, mz, FP, FN)                          \
  do {                                                                        \
    vd t_ = vmul(vfma(gz, rz, vfma(gy, ry, vmul(gx, rx))), k.h2);             \
    vd p_ = vmul(vfma(mz, rz, vfma(my, ry, vmul(mx, rx))), k.d2q);            \
    a[UX] = FN(mz, k.qy, FP(my, k.qz, vfma(rx, t_, vfma(gx, k.h1, a[UX]))));  \
    a[UY] = FN(mx, k.qz, FP(mz, k.qx, vfma(ry, t_, vfma(gy, k.h1, a[UY]))));  \
    a[UZ] = FN(my, k.qx, FP(mx, k.qy, vfma(rz, t_, vfma(gz, k.h1, a[UZ]))));  \
    a[WX] = vfma(rx, p_, vfma(mx, k.d1q, FN(gz, k.qy, FP(gy, k.qz, a[WX])))); \
    a[WY] = vfma(ry, p_, vfma(my, k.d1q, FN(gx, k.qz, FP(gz, k.qx, a[WY])))); \
    a[WZ] = vfma(rz, p_, vfma(mz, k.d1q, FN(gy, k.qx, FP(gx, k.qy, a[WZ])))); \
  } while (0)

/* Row block I: targets i of the block against sources j from i's group on. */
static void run_row(const rl_stokes *s, size_t I) {
  const size_t cap = s->cap, npad = s->npad;
  const double *f = s->soa;
  const size_t i0 = I * s->bs, i1 = i0 + s->bs < s->n ? i0 + s->bs : s->n;
  const double e2s = s->eps * s->eps;
  double *p[NOUT];
  for (int c = 0; c < NOUT; c++) {
    p[c] = s->part + (I * NOUT + (size_t)c) * cap;
    memset(p[c] + i0, 0, (npad - i0) * sizeof(double));
  }
  for (size_t i = i0; i < i1; i++) {
    const vd xi = vset(f[X * cap + i]), yi = vset(f[Y * cap + i]),
             zi = vset(f[Z * cap + i]);
    const vd gix = vset(f[GX * cap + i]), giy = vset(f[GY * cap + i]),
             giz = vset(f[GZ * cap + i]);
    const vd mix = vset(f[MX * cap + i]), miy = vset(f[MY * cap + i]),
             miz = vset(f[MZ * cap + i]);
    const size_t own = i / VL * VL; /* i's group */
    vd a[NOUT];
    for (int c = 0; c < NOUT; c++) a[c] = vset(0);
    for (size_t j = own; j < npad; j += VL) {
      vd rx = vsub(xi, vload(f + X * cap + j));
      vd ry = vsub(yi, vload(f + Y * cap + j));
      vd rz = vsub(zi, vload(f + Z * cap + j));
      vd r2 = vfma(rz, rz, vfma(ry, ry, vmul(rx, rx)));
      kern k = kernels(rx, ry, rz, r2, e2s);
      vd gjx = vload(f + GX * cap + j), gjy = vload(f + GY * cap + j),
         gjz = vload(f + GZ * cap + j);
      vd mjx = vload(f + MX * cap + j), mjy = vload(f + MY * cap + j),
         mjz = vload(f + MZ * cap + j);
      ADD_TERMS(a, gjx, gjy, gjz, mjx, mjy, mjz, vfma, vfnma);
      if (j == own) continue; /* i's own group: one-sided, each end in its turn */
      vd b[NOUT];
      for (int c = 0; c < NOUT; c++) b[c] = vload(p[c] + j);
      ADD_TERMS(b, gix, giy, giz, mix, miy, miz, vfnma, vfma);
      for (int c = 0; c < NOUT; c++) vstore(p[c] + j, b[c]);
    }
    for (int c = 0; c < NOUT; c++) p[c][i] += vsum(a[c]);
  }
}

/* Component c at node j of the rows I0 <= I < I1 added to sum, in I order:
   the one summation order of every split of the sums. */
static double fold(const rl_stokes *s, int c, size_t j, size_t I0, size_t I1, double sum) {
  for (size_t I = I0; I < I1; I++) sum += s->part[(I * NOUT + (size_t)c) * s->cap + j];
  return sum;
}

/* First node of block J (n for J = nb). */
static size_t block_start(const rl_stokes *s, size_t J) {
  return J * s->bs < s->n ? J * s->bs : s->n;
}

/* u, w of the nodes of block J: the sum over rows I <= J of P[I] in I order. */
static void reduce_block(const rl_stokes *s, size_t J) {
  const size_t j0 = block_start(s, J), j1 = block_start(s, J + 1);
  for (int c = 0; c < NOUT; c++) {
    double *out = c < WX ? s->u + c : s->w + (c - WX);
    for (size_t j = j0; j < j1; j++) out[3 * j] = fold(s, c, j, 0, J + 1, 0) / s->mu;
  }
}

/* Task t of the sums: a row (the first, longest ones go first), or after
   all rows the reduction of a range of blocks. */
static void stokes_task(void *ctx, size_t t) {
  rl_stokes *s = ctx;
  if (t < s->nb) {
    run_row(s, t);
    atomic_fetch_add_explicit(&s->rows_done, 1, memory_order_release);
  } else {
    while (atomic_load_explicit(&s->rows_done, memory_order_acquire) < s->nb)
      rl_cpu_relax();
    const size_t r = t - s->nb, nred = s->nb < NRED ? s->nb : NRED;
    for (size_t J = r * s->nb / nred; J < (r + 1) * s->nb / nred; J++) reduce_block(s, J);
  }
}

static void *alloc_aligned(size_t bytes) {
  return aligned_alloc(ALIGN, (bytes + ALIGN - 1) / ALIGN * ALIGN);
}

rl_stokes *rl_stokes_new(size_t nmax, rl_pool *pool) {
  if (nmax < 1 || !pool || nmax > ((size_t)-1 / sizeof(double) - ALIGN) / (NBMAX * NOUT))
    return NULL;
  rl_stokes *s = alloc_aligned(sizeof *s);
  if (!s) return NULL;
  memset(s, 0, sizeof *s);
  s->nmax = nmax;
  s->cap = padded(nmax);
  s->pool = pool;
  s->soa = alloc_aligned(NFIELD * s->cap * sizeof(double));
  s->part = alloc_aligned((size_t)NBMAX * NOUT * s->cap * sizeof(double));
  if (!s->soa || !s->part) {
    rl_stokes_free(s);
    return NULL;
  }
  /* Padding nodes carry no force or torque: they add exact zeros. */
  memset(s->soa, 0, NFIELD * s->cap * sizeof(double));
  atomic_init(&s->rows_done, 0);
  return s;
}

void rl_stokes_free(rl_stokes *s) {
  if (!s) return;
  free(s->soa);
  free(s->part);
  free(s);
}

/* Copy the input into the SoA arrays and set up the job of n nodes. */
static int load(rl_stokes *s, size_t n, const double *x, const double *g, const double *m,
                double eps, double mu, double *u, double *w, rl_err *err) {
  if (n > s->nmax || n < 1)
    return rl_err_set(err, RL_EINVAL, "Stokes sum of %zu nodes, made for 1..%zu", n, s->nmax);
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
  s->eps = eps;
  s->mu = mu;
  s->u = u;
  s->w = w;
  return RL_OK;
}

int rl_stokes_eval(rl_stokes *s, size_t n, const double *x, const double *g,
                   const double *m, double eps, double mu, double *u, double *w,
                   rl_err *err) {
  int rc = load(s, n, x, g, m, eps, mu, u, w, err);
  if (rc) return rc;
  atomic_store_explicit(&s->rows_done, 0, memory_order_relaxed);
  return rl_pool_run(s->pool, s->nb + (s->nb < NRED ? s->nb : NRED), stokes_task, s, err);
}

/* ---------- the sums split into parts (stokes_fast.h) ---------- */

/* Blocks [*b0, *b1) of part p of np: the cumulative cost of the rows (the
   source groups each target meets) cut into np nearly equal shares. */
static void split_blocks(size_t n, int np, int p, size_t *b0, size_t *b1) {
  const size_t npad = padded(n), bs = block_size(n), nb = (npad + bs - 1) / bs;
  unsigned long long total = 0, cost[NBMAX + 1];
  cost[0] = 0;
  for (size_t I = 0; I < nb; I++) {
    for (size_t i = I * bs; i < (I + 1) * bs && i < n; i++) total += npad - i / VL * VL;
    cost[I + 1] = total;
  }
  size_t cut[2];
  for (int k = 0; k < 2; k++) { /* the first block whose start reaches share p + k */
    unsigned long long want = total * (unsigned long long)(p + k) / (unsigned long long)np;
    size_t b = 0;
    while (b < nb && cost[b] < want) b++;
    cut[k] = b;
  }
  *b0 = cut[0];
  *b1 = cut[1];
}

void rl_stokes_split(size_t n, int nparts, int part, size_t *j0, size_t *j1) {
  size_t b0, b1, bs = block_size(n);
  split_blocks(n, nparts, part, &b0, &b1);
  *j0 = b0 * bs < n ? b0 * bs : n;
  *j1 = b1 * bs < n ? b1 * bs : n;
}

static void part_row_task(void *ctx, size_t t) {
  rl_stokes *s = ctx;
  run_row(s, s->b0 + t);
}

int rl_stokes_part_rows(rl_stokes *s, size_t n, const double *x, const double *g,
                        const double *m, double eps, double mu, int nparts, int part,
                        double *u, double *w, rl_err *err) {
  if (nparts < 1 || part < 0 || part >= nparts)
    return rl_err_set(err, RL_EINVAL, "part %d of %d parts", part, nparts);
  int rc = load(s, n, x, g, m, eps, mu, u, w, err);
  if (rc) return rc;
  split_blocks(n, nparts, part, &s->b0, &s->b1);
  return rl_pool_run(s->pool, s->b1 - s->b0, part_row_task, s, err);
}

/* Fold task t: the nodes of block b0 + t. */
static void part_fold_task(void *ctx, size_t t) {
  rl_stokes *s = ctx;
  const size_t J = s->b0 + t, j0 = block_start(s, J), j1 = block_start(s, J + 1);
  const size_t first = block_start(s, s->b0);
  for (size_t j = j0; j < j1; j++) {
    double *carry = s->carry + NOUT * (j - first);
    if (J < s->b1) { /* this part's own nodes: the sum is complete */
      for (int c = 0; c < NOUT; c++) {
        double *out = c < WX ? s->u + c : s->w + (c - WX);
        out[3 * j] = fold(s, c, j, s->b0, J + 1, s->b0 ? carry[c] : 0) / s->mu;
      }
    } else {
      for (int c = 0; c < NOUT; c++) carry[c] = fold(s, c, j, s->b0, s->b1, s->b0 ? carry[c] : 0);
    }
  }
}

int rl_stokes_part_fold(rl_stokes *s, double *carry, rl_err *err) {
  s->carry = carry;
  return rl_pool_run(s->pool, s->nb - s->b0, part_fold_task, s, err);
}
