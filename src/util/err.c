#include "util/err.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

int rl_err_set(rl_err *e, int code, const char *fmt, ...) {
  if (!e) return code;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(e->msg, sizeof e->msg, fmt, ap);
  va_end(ap);
  e->code = code;
  return code;
}

int rl_err_wrap(rl_err *e, int code, const char *fmt, ...) {
  if (!e) return code;
  char old[sizeof e->msg];
  memcpy(old, e->msg, sizeof old);
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(e->msg, sizeof e->msg, fmt, ap);
  va_end(ap);
  /* then ": " and the old message, as much as fits */
  size_t len = strlen(e->msg);
  for (const char *p = ": "; *p && len + 1 < sizeof e->msg; p++) e->msg[len++] = *p;
  for (const char *p = old; *p && len + 1 < sizeof e->msg; p++) e->msg[len++] = *p;
  e->msg[len] = '\0';
  e->code = code;
  return code;
}

void rl_err_clear(rl_err *e) {
  if (!e) return;
  e->code = RL_OK;
  e->msg[0] = '\0';
}
