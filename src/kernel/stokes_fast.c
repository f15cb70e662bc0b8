/*
** The stepper's Stokes sums. First version: the reference loop; the fast,
** threaded, symmetric version replaces this file (issue "Speed").
*/
#include "kernel/stokes.h"

#include <stdlib.h>

struct rl_stokes {
  size_t nmax;
  int nthreads;
};

rl_stokes *rl_stokes_new(size_t nmax) {
  rl_stokes *s = malloc(sizeof *s);
  if (!s) return NULL;
  s->nmax = nmax;
  s->nthreads = 1;
  return s;
}

void rl_stokes_free(rl_stokes *s) { free(s); }

int rl_stokes_set_threads(rl_stokes *s, int nthreads) {
  if (nthreads < 1) return -1;
  s->nthreads = nthreads;
  return 0;
}

int rl_stokes_threads(const rl_stokes *s) { return s->nthreads; }

int rl_stokes_eval(rl_stokes *s, size_t n, const double *x, const double *g,
                   const double *m, double eps, double mu, double *u, double *w) {
  if (n > s->nmax) return -1;
  rl_stokes_reference(n, x, g, m, eps, mu, u, w);
  return 0;
}
