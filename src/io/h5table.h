/*
** A table written as an HDF5 file: one 1-D dataset per column (integers,
** doubles or variable-length UTF-8 strings) at the root, all of one
** length, the column order in the root attribute "columns" (names joined
** by ','), and string attributes of the caller's. The sweeps' results
** tables (lua/rodlab/sweep.lua) are written with it.
*/
#ifndef RL_H5TABLE_H
#define RL_H5TABLE_H

#include <stddef.h>

#include "util/err.h"

typedef enum rl_col_type { RL_COL_INTEGER, RL_COL_NUMBER, RL_COL_STRING } rl_col_type;

typedef struct rl_column {
  const char *name; /* no '/', no ',', not "." */
  rl_col_type type;
  const long long *integers; /* nrows of the one the type says */
  const double *numbers;
  const char *const *strings;
} rl_column;

/* Create path (replacing a file there) with the columns and the attributes
   names[i] = values[i]. */
int rl_h5_table_write(const char *path, size_t nrows, size_t ncols, const rl_column *cols,
                      size_t nattrs, const char *const *names, const char *const *values,
                      rl_err *err);

#endif
