/*
** The one path gate (path.h). The name checks are not proof against
** another process swapping a directory for a symbolic link between the
** check and the open.
*/
#define _XOPEN_SOURCE 700 /* realpath */
#include "util/path.h"

#include <errno.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* Whether real (a resolved path) is dir or below it. */
static int below(const char *real, const char *dir) {
  size_t n = strlen(dir);
  if (strncmp(real, dir, n) != 0) return 0;
  return real[n] == '\0' || real[n] == '/' || (n == 1 && dir[0] == '/');
}

/* Whether path (shorter than PATH_MAX) resolves at or below root. */
static int inside(const char *path, size_t len, const char *root) {
  char buf[PATH_MAX], real[PATH_MAX];
  memcpy(buf, path, len + 1);
  for (;;) {
    if (realpath(buf[0] ? buf : ".", real)) return below(real, root);
    struct stat st;
    if (errno != ENOENT || lstat(buf, &st) == 0) return 0; /* a dangling link */
    char *slash = strrchr(buf, '/');
    const char *last = slash ? slash + 1 : buf;
    if (strcmp(last, "..") == 0) return 0;
    if (!slash) {
      buf[0] = '\0'; /* the working directory itself */
    } else if (slash == buf) {
      return 0; /* "/name": the root exists, so this means an error */
    } else {
      *slash = '\0';
    }
  }
}

int rl_path_check(const char *path, size_t len, const char *root, const char *where,
                  rl_err *err) {
  if (len == 0) return rl_err_set(err, RL_EINVAL, "the file name is empty");
  if (memchr(path, '\0', len))
    return rl_err_set(err, RL_EINVAL, "the file name '%s\\0...' holds a NUL byte", path);
  if (!root) return RL_OK;
  if (len >= PATH_MAX)
    return rl_err_set(err, RL_EINVAL, "the file name '%.40s...' is too long (%zu bytes)", path, len);
  if (!inside(path, len, root))
    return rl_err_set(err, RL_EINVAL, "'%s' is outside %s", path, where);
  return RL_OK;
}
