/*
** Run locks (lock.h): each process of run R holds a shared lock on byte
** RUN_AT + R of the file; a process of another run finds it with
** F_OFD_GETLK over every other run's byte. Byte 0, held exclusively while
** a process looks and takes, makes the two one step.
*/
#define _GNU_SOURCE /* F_OFD_SETLK */
#include "util/lock.h"

#include <errno.h>
#include <fcntl.h>
#include <string.h>
#include <unistd.h>

#define RUN_AT ((off_t)1 << 40)

int rl_lock_range(int fd, short type, long long at, long long len, int wait) {
  struct flock fl;
  memset(&fl, 0, sizeof fl);
  fl.l_type = type;
  fl.l_whence = SEEK_SET;
  fl.l_start = (off_t)at;
  fl.l_len = (off_t)len;
  return fcntl(fd, wait ? F_OFD_SETLKW : F_OFD_SETLK, &fl);
}

long long rl_lock_holder(int fd, long long at, long long len) {
  struct flock q;
  memset(&q, 0, sizeof q);
  q.l_type = F_WRLCK;
  q.l_whence = SEEK_SET;
  q.l_start = (off_t)at;
  q.l_len = (off_t)len;
  if (fcntl(fd, F_OFD_GETLK, &q) != 0 || q.l_type == F_UNLCK) return -1;
  return (long long)q.l_start;
}

/* The id of a run other than `run` holding a lock in [at, at + len)
   (len 0: to the end), or 0. */
static long long other(int fd, off_t at, off_t len) {
  long long h = rl_lock_holder(fd, at, len);
  return h < 0 ? 0 : h - RUN_AT;
}

int rl_lock_run(const char *path, long long run, int *fd, long long *holder, rl_err *err) {
  *holder = 0;
  if (run < 1 || run >= RL_LOCK_MAX_RUN)
    return rl_err_set(err, RL_EINVAL, "run id %lld is not in 1..2^40-1", run);
  int d = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (d < 0) return rl_err_set(err, RL_EIO, "cannot open the lock '%s': %s", path, strerror(errno));
  if (rl_lock_range(d, F_WRLCK, 0, 1, 1) != 0) {
    int e = errno;
    close(d);
    return rl_err_set(err, RL_EIO, "cannot lock '%s': %s", path, strerror(e));
  }
  long long h = other(d, RUN_AT, (off_t)run);
  if (!h) h = other(d, RUN_AT + (off_t)run + 1, 0);
  int rc = RL_OK;
  if (h) {
    *holder = h;
    rc = rl_err_set(err, RL_EIO, "'%s' is held by run %lld", path, h);
  } else if (rl_lock_range(d, F_RDLCK, RUN_AT + run, 1, 0) != 0) {
    rc = rl_err_set(err, RL_EIO, "cannot lock '%s': %s", path, strerror(errno));
  }
  rl_lock_range(d, F_UNLCK, 0, 1, 0);
  if (rc) {
    close(d);
    return rc;
  }
  *fd = d;
  return RL_OK;
}
