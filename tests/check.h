/* A minimal check harness for the C tests: count, report, exit status. */
#ifndef RL_CHECK_H
#define RL_CHECK_H

#include <math.h>
#include <stdio.h>

static int check_passed, check_failed;

#define CHECK(cond, ...)                                              \
  do {                                                                \
    if (cond) {                                                       \
      check_passed++;                                                 \
    } else {                                                          \
      check_failed++;                                                 \
      fprintf(stderr, "%s:%d: FAIL %s: ", __FILE__, __LINE__, #cond); \
      fprintf(stderr, __VA_ARGS__);                                   \
      fputc('\n', stderr);                                            \
    }                                                                 \
  } while (0)

/* |a - b| <= tol * max(1, |b|) */
#define CHECK_CLOSE(a, b, tol)                                          \
  CHECK(fabs((a) - (b)) <= (tol) * fmax(1.0, fabs(b)), "%s = %.17g, %s = %.17g", \
        #a, (double)(a), #b, (double)(b))

/* Reproducible uniform numbers in [-1, 1) (xorshift64): the same sequence
   in every run. */
static unsigned long long check_rng_state = 88172645463325252ULL;
static inline double check_uniform(void) {
  check_rng_state ^= check_rng_state << 13;
  check_rng_state ^= check_rng_state >> 7;
  check_rng_state ^= check_rng_state << 17;
  return (double)(check_rng_state >> 11) / 4503599627370496.0 - 1.0;
}

/* Restarts the sequence of check_uniform from seed (nonzero). */
static inline void check_seed(unsigned long long seed) { check_rng_state = seed; }

static int check_report(const char *name) {
  printf("%s: %d passed, %d failed\n", name, check_passed, check_failed);
  return check_failed ? 1 : 0;
}

#endif
