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

#if defined(__x86_64__)
#include <immintrin.h>
#endif
#include <math.h>

/*
** The sums run on vectors of VL = 8 doubles on every machine, so that the
** blocks, the order of every sum and the split over MPI ranks, and with
** them every bit of u and w, do not depend on the CPU. The row kernel
** (stokes_row.h) is compiled three times: with AVX-512, with AVX2 + FMA
** (two halves of four) and in plain C (GCC's vector extension), and
** run_row takes the first this CPU runs: a binary built on one node runs
** on any other (no -march=native, RL_NATIVE). Every lane is one IEEE
** operation (fma one rounding, as the hardware's) and vsum adds in
** _mm512_reduce_add_pd's order, so all three give the same bits. Without
** FMA in hardware fma() is libm's, exact but slow.
*/
#define VL 8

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


#if defined(__x86_64__)
#pragma GCC push_options
#pragma GCC target("avx512f")
#define vd __m512d
#define vset _mm512_set1_pd
#define vload _mm512_load_pd
#define vstore _mm512_store_pd
#define vadd _mm512_add_pd
#define vsub _mm512_sub_pd
#define vmul _mm512_mul_pd
#define vdiv _mm512_div_pd
#define vsqrt _mm512_sqrt_pd
#define vfma _mm512_fmadd_pd   /* a b + c */
#define vfnma _mm512_fnmadd_pd /* c - a b */
#define vfms _mm512_fmsub_pd   /* a b - c */
#define vsum _mm512_reduce_add_pd
#define kern kern_avx512
#define kernels kernels_avx512
#define run_row run_row_avx512
#include "kernel/stokes_row.h"
#pragma GCC pop_options

/* AVX2 + FMA: a vector is two halves of four, and vsum adds as AVX-512's. */
#pragma GCC push_options
#pragma GCC target("avx2,fma")
typedef struct { __m256d lo, hi; } vd2;
#define VD2_OP(name, op)                                                 \
  static inline vd2 name(vd2 a, vd2 b) {                                 \
    return (vd2){ op(a.lo, b.lo), op(a.hi, b.hi) };                      \
  }
#define VD2_OP3(name, op)                                                \
  static inline vd2 name(vd2 a, vd2 b, vd2 c) {                          \
    return (vd2){ op(a.lo, b.lo, c.lo), op(a.hi, b.hi, c.hi) };          \
  }
static inline vd2 vset2(double a) { return (vd2){ _mm256_set1_pd(a), _mm256_set1_pd(a) }; }
static inline vd2 vload2(const double *p) { return (vd2){ _mm256_load_pd(p), _mm256_load_pd(p + 4) }; }
static inline void vstore2(double *p, vd2 a) { _mm256_store_pd(p, a.lo); _mm256_store_pd(p + 4, a.hi); }
VD2_OP(vadd2, _mm256_add_pd)
VD2_OP(vsub2, _mm256_sub_pd)
VD2_OP(vmul2, _mm256_mul_pd)
VD2_OP(vdiv2, _mm256_div_pd)
static inline vd2 vsqrt2(vd2 a) { return (vd2){ _mm256_sqrt_pd(a.lo), _mm256_sqrt_pd(a.hi) }; }
VD2_OP3(vfma2, _mm256_fmadd_pd)
VD2_OP3(vfnma2, _mm256_fnmadd_pd)
VD2_OP3(vfms2, _mm256_fmsub_pd)
static inline double vsum2(vd2 a) {
  const __m256d t = _mm256_add_pd(a.hi, a.lo);
  const __m128d h = _mm_add_pd(_mm256_extractf128_pd(t, 1), _mm256_castpd256_pd128(t));
  return h[0] + h[1];
}
#define vd vd2
#define vset vset2
#define vload vload2
#define vstore vstore2
#define vadd vadd2
#define vsub vsub2
#define vmul vmul2
#define vdiv vdiv2
#define vsqrt vsqrt2
#define vfma vfma2
#define vfnma vfnma2
#define vfms vfms2
#define vsum vsum2
#define kern kern_avx2
#define kernels kernels_avx2
#define run_row run_row_avx2
#include "kernel/stokes_row.h"
#pragma GCC pop_options
#endif

#pragma GCC diagnostic ignored "-Wpsabi" /* vd is passed only to inlined helpers */
typedef double vd __attribute__((vector_size(VL * sizeof(double))));
static inline vd vset(double a) { return (vd){ a, a, a, a, a, a, a, a }; }
static inline vd vload(const double *p) { vd a; memcpy(&a, p, sizeof a); return a; }
static inline void vstore(double *p, vd a) { memcpy(p, &a, sizeof a); }
static inline vd vadd(vd a, vd b) { return a + b; }
static inline vd vsub(vd a, vd b) { return a - b; }
static inline vd vmul(vd a, vd b) { return a * b; }
static inline vd vdiv(vd a, vd b) { return a / b; }
static inline vd vsqrt(vd a) {
  for (int k = 0; k < VL; k++) a[k] = sqrt(a[k]);
  return a;
}
static inline vd vfma(vd a, vd b, vd c) {
  for (int k = 0; k < VL; k++) c[k] = fma(a[k], b[k], c[k]);
  return c;
}
static inline vd vfnma(vd a, vd b, vd c) {
  for (int k = 0; k < VL; k++) c[k] = fma(-a[k], b[k], c[k]);
  return c;
}
static inline vd vfms(vd a, vd b, vd c) {
  for (int k = 0; k < VL; k++) c[k] = fma(a[k], b[k], -c[k]);
  return c;
}
static inline double vsum(vd a) {
  const double t0 = a[4] + a[0], t1 = a[5] + a[1], t2 = a[6] + a[2], t3 = a[7] + a[3];
  return (t2 + t0) + (t3 + t1);
}
#define run_row run_row_any
#include "kernel/stokes_row.h"

static void run_row(const rl_stokes *s, size_t I) {
#if defined(__x86_64__)
  if (__builtin_cpu_supports("avx512f")) {
    run_row_avx512(s, I);
    return;
  }
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
    run_row_avx2(s, I);
    return;
  }
#endif
  run_row_any(s, I);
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
