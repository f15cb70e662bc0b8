/*
** The writer's hold on its files (internal to src/io): rodlab's own lock,
** which keeps a second writer out of a file (HDF5's are off in the
** writer), and putting a file built beside its path into place.
*/
#ifndef RL_H5LOCK_H
#define RL_H5LOCK_H

#include <stddef.h>

#include "util/err.h"

/*
** Lock the file path names (creating it if create): 0 and the descriptor
** that holds the lock in *fd; 1 if another process holds it (*holder: its
** pid, 0 if unknown); -1 with errno.
*/
int h5_lock_path(const char *path, int create, int *fd, long *holder);
/* Whether a run is writing path (holds its lock): 1 and *holder its pid
   (0 if unknown), 0 if none, -1 with errno if path cannot be opened. */
int h5_lock_writer(const char *path, long *holder);
/* RL_EIO: path is being `what` ("created", "written") by the holder. */
int h5_refuse_held(rl_err *err, const char *path, const char *what, long holder);
/* from (path.part) into place at to: replacing it, or only if there is none
   (noreplace; EEXIST then). 0, or -1 with errno. */
int h5_publish(const char *from, const char *to, int noreplace);
/* The first keep bytes of path, then suffix (malloc'd; NULL without memory). */
char *h5_with_suffix(const char *path, size_t keep, const char *suffix);

#endif
