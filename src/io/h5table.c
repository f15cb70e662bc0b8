/*
** io/h5table.h. Datasets are contiguous (a table is written once) and use
** the 1.8 file format, like the run files; no object records its time, so
** the same table gives the same bytes.
*/
#include "io/h5table.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <hdf5.h>

#include "io/h5read.h"

/* A variable-length UTF-8 string type (h5py reads it as str). */
static hid_t vlen_string(void) {
  hid_t t = H5Tcopy(H5T_C_S1);
  if (t >= 0 && (H5Tset_size(t, H5T_VARIABLE) < 0 || H5Tset_cset(t, H5T_CSET_UTF8) < 0)) {
    H5Tclose(t);
    return -1;
  }
  return t;
}

static int write_attr(hid_t file, const char *name, const char *value) {
  hid_t t = vlen_string(), space = H5Screate(H5S_SCALAR), a = -1;
  int rc = -1;
  if (t >= 0 && space >= 0) a = H5Acreate2(file, name, t, space, H5P_DEFAULT, H5P_DEFAULT);
  if (a >= 0 && H5Awrite(a, t, &value) >= 0) rc = 0;
  if (a >= 0) H5Aclose(a);
  if (space >= 0) H5Sclose(space);
  if (t >= 0) H5Tclose(t);
  return rc;
}

static int write_column(hid_t file, size_t nrows, const rl_column *c) {
  hsize_t dims[1] = {nrows};
  hid_t filetype, memtype;
  const void *buf;
  switch (c->type) {
  case RL_COL_INTEGER:
    filetype = H5T_STD_I64LE, memtype = H5T_NATIVE_LLONG, buf = c->integers;
    break;
  case RL_COL_NUMBER:
    filetype = H5T_IEEE_F64LE, memtype = H5T_NATIVE_DOUBLE, buf = c->numbers;
    break;
  default:
    filetype = memtype = vlen_string(), buf = c->strings;
    if (filetype < 0) return -1;
    break;
  }
  int rc = -1;
  hid_t space = H5Screate_simple(1, dims, NULL), dcpl = H5Pcreate(H5P_DATASET_CREATE), d = -1;
  if (space >= 0 && dcpl >= 0 && H5Pset_obj_track_times(dcpl, 0) >= 0)
    d = H5Dcreate2(file, c->name, filetype, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  if (dcpl >= 0) H5Pclose(dcpl);
  if (d >= 0 && (nrows == 0 || H5Dwrite(d, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) >= 0))
    rc = 0;
  if (d >= 0) H5Dclose(d);
  if (space >= 0) H5Sclose(space);
  if (c->type == RL_COL_STRING) H5Tclose(filetype);
  return rc;
}

int rl_h5_table_write(const char *path, size_t nrows, size_t ncols, const rl_column *cols,
                      size_t nattrs, const char *const *names, const char *const *values,
                      rl_err *err) {
  size_t joined = 1;
  for (size_t i = 0; i < ncols; i++) {
    const char *n = cols[i].name;
    if (!*n || strchr(n, '/') || strchr(n, ',') || strcmp(n, ".") == 0)
      return rl_err_set(err, RL_EINVAL, "column name '%s': it must be non-empty, without '/' "
                        "or ','", n);
    for (size_t j = 0; j < i; j++)
      if (strcmp(cols[j].name, n) == 0)
        return rl_err_set(err, RL_EINVAL, "column '%s' twice", n);
    joined += strlen(n) + 1;
  }
  char *list = malloc(joined);
  if (!list) return rl_err_set(err, RL_ENOMEM, "no memory for the column names");
  list[0] = '\0';
  for (size_t i = 0; i < ncols; i++) {
    if (i) strcat(list, ",");
    strcat(list, cols[i].name);
  }
  rl_h5_quiet();
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS), fcpl = H5Pcreate(H5P_FILE_CREATE), file = -1;
  if (fapl >= 0 && fcpl >= 0 && H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_V18) >= 0 &&
      H5Pset_obj_track_times(fcpl, 0) >= 0)
    file = H5Fcreate(path, H5F_ACC_TRUNC, fcpl, fapl);
  if (fapl >= 0) H5Pclose(fapl);
  if (fcpl >= 0) H5Pclose(fcpl);
  if (file < 0) {
    free(list);
    rl_h5_fail(err, NULL, "cannot create table file '%s'", path);
    return RL_EIO;
  }
  int rc = write_attr(file, "columns", list);
  free(list);
  for (size_t i = 0; rc == 0 && i < nattrs; i++) rc = write_attr(file, names[i], values[i]);
  if (rc < 0) rl_h5_fail(err, NULL, "cannot write the attributes of '%s'", path);
  for (size_t i = 0; rc == 0 && i < ncols; i++)
    if ((rc = write_column(file, nrows, &cols[i])) < 0)
      rl_h5_fail(err, NULL, "cannot write column '%s' of '%s'", cols[i].name, path);
  if (H5Fclose(file) < 0 && rc == 0) rc = rl_h5_fail(err, NULL, "cannot close '%s'", path);
  if (rc) remove(path); /* no half table */
  return rc ? RL_EIO : RL_OK;
}
