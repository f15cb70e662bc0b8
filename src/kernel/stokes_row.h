/*
** The row kernel of the Stokes sums (stokes_fast.c), written once for the
** vector operations the includer defines (vd, VL, vset ... vsum) and
** compiled once per instruction set: the includer names kern, kernels and
** run_row for each, and this file's end forgets every name the includer
** defined, for the next. Not a public header.
*/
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
#ifndef ADD_TERMS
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
#endif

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

#undef vd
#undef vset
#undef vload
#undef vstore
#undef vadd
#undef vsub
#undef vmul
#undef vdiv
#undef vsqrt
#undef vfma
#undef vfnma
#undef vfms
#undef vsum
#undef kern
#undef kernels
#undef run_row
