/*
** The writer's lock and the files it puts into place (h5lock.h). The lock
** is an open file description lock (F_OFD_SETLK): HDF5 closing its own
** descriptors of the file does not release it, as it would a POSIX lock.
** It is taken before HDF5 touches the file.
*/
#define _GNU_SOURCE /* F_OFD_SETLK, renameat2 */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "io/h5lock.h"
#include "util/lock.h"

/* A writer locks byte 0 of the file, and byte PID_AT + its pid, which another
   process finds with F_OFD_GETLK: an open file description lock has no pid. */
#define PID_AT ((off_t)1 << 40)

int h5_lock_path(const char *path, int create, int *fd, long *holder) {
  for (;;) {
    /* never through a symbolic link: a planted path.part must not name a file elsewhere */
    int d = open(path, O_RDWR | O_CLOEXEC | O_NOFOLLOW | (create ? O_CREAT : 0), 0666);
    if (d < 0) return -1;
    if (rl_lock_range(d, F_WRLCK, 0, 1, 0) < 0) {
      int e = errno;
      if (e == EAGAIN || e == EACCES) {
        long long h = rl_lock_holder(d, PID_AT, 0); /* to the end, and beyond */
        *holder = h < 0 ? 0 : (long)(h - PID_AT);
        close(d);
        return 1;
      }
      close(d);
      errno = e;
      return -1;
    }
    rl_lock_range(d, F_WRLCK, PID_AT + getpid(), 1, 0); /* only names the holder */
    struct stat a, b;
    if (fstat(d, &a) == 0 && stat(path, &b) == 0 && a.st_dev == b.st_dev &&
        a.st_ino == b.st_ino) {
      *fd = d;
      return 0;
    }
    close(d); /* renamed or removed before we had it: lock what path names now */
  }
}

int h5_lock_writer(const char *path, long *holder) {
  int d = open(path, O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (d < 0) return -1;
  int locked = rl_lock_holder(d, 0, 1) >= 0;
  long long at = locked ? rl_lock_holder(d, PID_AT, 0) : -1;
  *holder = at >= 0 ? (long)(at - PID_AT) : 0;
  close(d);
  return locked;
}

int h5_refuse_held(rl_err *err, const char *path, const char *what, long holder) {
  if (holder > 0)
    return rl_err_set(err, RL_EIO, "output file '%s' is being %s by another run (pid %ld); "
                      "it is left alone", path, what, holder);
  return rl_err_set(err, RL_EIO, "output file '%s' is being %s by another run; it is left "
                    "alone", path, what);
}

int h5_publish(const char *from, const char *to, int noreplace) {
  if (noreplace) {
    if (renameat2(AT_FDCWD, from, AT_FDCWD, to, RENAME_NOREPLACE) == 0) return 0;
    if (errno != EINVAL && errno != ENOSYS) return -1;
    if (access(to, F_OK) == 0) { /* no RENAME_NOREPLACE here: the check we can make */
      errno = EEXIST;
      return -1;
    }
  }
  return rename(from, to);
}

char *h5_with_suffix(const char *path, size_t keep, const char *suffix) {
  char *s = malloc(keep + strlen(suffix) + 1);
  if (s) {
    memcpy(s, path, keep);
    strcpy(s + keep, suffix);
  }
  return s;
}
