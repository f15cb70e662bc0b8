/*
** The one path gate: every name of a file that rodlab opens, makes or
** replaces on a script's behalf goes through rl_path_check first.
*/
#ifndef RL_PATH_H
#define RL_PATH_H

#include <stddef.h>

#include "util/err.h"

/*
** RL_OK if the len bytes at path name a file rodlab may use: not empty, no
** NUL byte (the C library would open a shorter name than the one given),
** and, if root is not NULL (a directory as realpath gives it), at or below
** root once symbolic links are resolved. The file, and directories leading
** to it, need not exist yet: the longest existing prefix must resolve below
** root and the rest must not climb with ".."; a dangling link is refused
** (it leads anywhere). Else RL_EINVAL, and err says why, naming root as
** `where` ("the working directory").
*/
int rl_path_check(const char *path, size_t len, const char *root, const char *where,
                  rl_err *err);

#endif
