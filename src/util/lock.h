/*
** The lock of a folder that several processes of one run share (the
** cases of a sweep run as a job array): processes of the same run hold it
** together, a process of another run is refused and told who holds it.
** An open file description lock: it goes with the process, however it ends.
*/
#ifndef RL_LOCK_H
#define RL_LOCK_H

#include "util/err.h"

/* The two steps every lock of rodlab is made of (this file's run locks and
   the HDF5 writer's, io/h5lock.c), on open file description locks, which
   go with the descriptor whatever else the process opens or closes:
   rl_lock_range sets (type F_RDLCK, F_WRLCK or F_UNLCK) the bytes
   [at, at + len) (len 0: to the end), waiting if wait; 0 or -1 with errno.
   rl_lock_holder gives the first byte of [at, at + len) that another
   description holds a lock on, or -1 if none. */
int rl_lock_range(int fd, short type, long long at, long long len, int wait);
long long rl_lock_holder(int fd, long long at, long long len);

#define RL_LOCK_MAX_RUN ((long long)1 << 40)

/*
** Takes the lock of run `run` (1 .. RL_LOCK_MAX_RUN - 1) on the file path,
** made if need be: RL_OK and *fd (closing it lets go). RL_EIO if a process
** of another run holds it (*holder: that run's id) or the file cannot be
** opened or locked (*holder 0); err says which.
*/
int rl_lock_run(const char *path, long long run, int *fd, long long *holder, rl_err *err);

#endif
