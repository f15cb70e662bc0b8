/*
** The lock of a folder that several processes of one run share (the
** cases of a sweep run as a job array): processes of the same run hold it
** together, a process of another run is refused and told who holds it.
** An open file description lock: it goes with the process, however it ends.
*/
#ifndef RL_LOCK_H
#define RL_LOCK_H

#include "util/err.h"

#define RL_LOCK_MAX_RUN ((long long)1 << 40)

/*
** Takes the lock of run `run` (1 .. RL_LOCK_MAX_RUN - 1) on the file path,
** made if need be: RL_OK and *fd (closing it lets go). RL_EIO if a process
** of another run holds it (*holder: that run's id) or the file cannot be
** opened or locked (*holder 0); err says which.
*/
int rl_lock_run(const char *path, long long run, int *fd, long long *holder, rl_err *err);

#endif
