/*
** How the C API says why it refused or failed: every call that can fail
** takes an rl_err (which may be NULL) and returns its code; the message
** names the parameter and the value, so a binding only forwards it.
*/
#ifndef RL_ERR_H
#define RL_ERR_H

#include <stddef.h>

enum {
  RL_OK = 0,
  RL_EINVAL = 1,     /* bad argument */
  RL_ENOMEM = 2,     /* out of memory */
  RL_ECALLBACK = 3,  /* a user callback (Omega, stop) failed */
  RL_EUNSTABLE = 4,  /* the run blew up */
  RL_EINTERRUPT = 5, /* interrupted (a signal) */
  RL_EIO = 6         /* reading or writing a file */
};

typedef struct rl_err {
  int code;
  char msg[1024];
} rl_err;

#if defined(__GNUC__)
#define RL_PRINTF(f, a) __attribute__((format(printf, f, a)))
#else
#define RL_PRINTF(f, a)
#endif

/* Sets e (if not NULL) to code and the formatted message; returns code. */
int rl_err_set(rl_err *e, int code, const char *fmt, ...) RL_PRINTF(3, 4);
/* Puts "<formatted>: " before e's message (if e is not NULL) and returns
   code, the failure being wrapped: a NULL e never turns it into RL_OK. */
int rl_err_wrap(rl_err *e, int code, const char *fmt, ...) RL_PRINTF(3, 4);
void rl_err_clear(rl_err *e);

#endif
