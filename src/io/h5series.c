/*
** Attributes, groups and extendible series of the writer (h5series.h).
**
** Every series is a chunked dataset, unlimited along the record axis, whose
** rows are written one record at a time; a reader or a continued writer
** trusts only the rows below the length of /time (h5out.c).
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "io/h5series.h"

const char *const h5_energy_names[NCOMP] = {
  "bend", "twist", "shear", "stretch", "tether", "total"
};

/* ---------- attributes ---------- */

/* Creates or replaces the attribute name of obj. */
int h5_attr_write(hid_t obj, const char *name, hid_t type, hid_t space,
                      const void *buf) {
  if (H5Aexists(obj, name) > 0 && H5Adelete(obj, name) < 0) return -1;
  hid_t a = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  if (a < 0) return -1;
  herr_t rc = H5Awrite(a, type, buf);
  H5Aclose(a);
  return rc < 0 ? -1 : 0;
}

/* An array attribute of the given shape (rank 0: a scalar). */
int h5_attr_array(hid_t obj, const char *name, hid_t type, int rank, const hsize_t *dims,
                      const void *v) {
  hid_t space = rank ? H5Screate_simple(rank, dims, NULL) : H5Screate(H5S_SCALAR);
  if (space < 0) return -1;
  int rc = h5_attr_write(obj, name, type, space, v);
  H5Sclose(space);
  return rc;
}

int h5_attr_doubles(hid_t obj, const char *name, const double *v, hsize_t len) {
  return h5_attr_array(obj, name, H5T_NATIVE_DOUBLE, len != 1, &len, v);
}

int h5_attr_double(hid_t obj, const char *name, double v) {
  return h5_attr_doubles(obj, name, &v, 1);
}

int h5_attr_long(hid_t obj, const char *name, long long v) {
  return h5_attr_array(obj, name, H5T_NATIVE_LLONG, 0, NULL, &v);
}

/* A variable-length UTF-8 string: h5py reads it as str (a fixed-length one
   would come back as bytes). */
int h5_attr_string(hid_t obj, const char *name, const char *s) {
  if (!s) s = "";
  hid_t type = H5Tcopy(H5T_C_S1);
  if (type < 0) return -1;
  int rc = -1;
  hid_t space = H5Screate(H5S_SCALAR);
  if (space >= 0 && H5Tset_size(type, H5T_VARIABLE) >= 0 &&
      H5Tset_cset(type, H5T_CSET_UTF8) >= 0)
    rc = h5_attr_write(obj, name, type, space, &s);
  if (space >= 0) H5Sclose(space);
  H5Tclose(type);
  return rc;
}

/*
** What a run updates when it ends (the stop reason, the final step, the
** record count, the stats) is created with the file in its final size and
** rewritten in place: a fixed-length string and int64 scalars. Replacing a
** variable-length string takes several writes (a heap object, the file's
** end, the attribute), and a kill between them left it unreadable.
*/
#define REASON_SIZE 1024
static const char *const stats_names[5] = {"stats_steps", "stats_flow_evaluations",
                                           "stats_jacobians", "stats_linear_iterations",
                                           "stats_rejected"};

static hid_t fixed_string_type(void) {
  hid_t type = H5Tcopy(H5T_C_S1);
  if (type >= 0 && (H5Tset_size(type, REASON_SIZE) < 0 || H5Tset_strpad(type, H5T_STR_NULLPAD) < 0 ||
                    H5Tset_cset(type, H5T_CSET_UTF8) < 0)) {
    H5Tclose(type);
    return -1;
  }
  return type;
}

/* Rewrite the attribute name of obj in place with buf of type; an attribute
   of another shape or type (a file of an older rodlab) is replaced. */
int h5_attr_update(hid_t obj, const char *name, hid_t type, const void *buf) {
  if (H5Aexists(obj, name) > 0) {
    hid_t a = H5Aopen(obj, name, H5P_DEFAULT), ft = a >= 0 ? H5Aget_type(a) : -1;
    int same = ft >= 0 && H5Tequal(ft, type) > 0;
    herr_t rc = same ? H5Awrite(a, type, buf) : -1;
    if (ft >= 0) H5Tclose(ft);
    if (a >= 0) H5Aclose(a);
    if (same) return rc < 0 ? -1 : 0;
  }
  return h5_attr_array(obj, name, type, 0, NULL, buf);
}

/* A why-the-run-ended string (at most REASON_SIZE bytes, cut), in place. */
int h5_attr_reason(hid_t obj, const char *name, const char *s) {
  char buf[REASON_SIZE];
  memset(buf, 0, sizeof buf);
  strncpy(buf, s ? s : "", sizeof buf);
  hid_t type = fixed_string_type();
  int rc = type >= 0 ? h5_attr_update(obj, name, type, buf) : -1;
  if (type >= 0) H5Tclose(type);
  return rc;
}

int h5_attr_count(hid_t obj, const char *name, long long v) {
  return h5_attr_update(obj, name, H5T_NATIVE_LLONG, &v);
}

/* The attributes a run's end rewrites, in their final shape: for the file
   (records too) and for its /runs/K group. */
int h5_end_attrs(hid_t obj, const char *reason, long final_step, long records,
                     const rl_sim_stats *st) {
  const long long v[5] = {st->steps, st->flow_evaluations, st->jacobians,
                          st->linear_iterations, st->rejected};
  if (h5_attr_reason(obj, "stop_reason", reason) < 0 || h5_attr_count(obj, "final_step", final_step) < 0 ||
      (records >= 0 && h5_attr_count(obj, "records", records) < 0))
    return -1;
  for (int i = 0; i < 5; i++)
    if (h5_attr_count(obj, stats_names[i], v[i]) < 0) return -1;
  return 0;
}

/* A numeric attribute of len values as doubles; -1 if missing or another size. */
int h5_attr_read(hid_t obj, const char *name, double *v, hssize_t len) {
  if (H5Aexists(obj, name) <= 0) return -1;
  hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  if (a < 0) return -1;
  hid_t space = H5Aget_space(a);
  int rc = space >= 0 && H5Sget_simple_extent_npoints(space) == len &&
           H5Aread(a, H5T_NATIVE_DOUBLE, v) >= 0 ? 0 : -1;
  if (space >= 0) H5Sclose(space);
  H5Aclose(a);
  return rc;
}

void h5_now_utc(char buf[32]) {
  time_t now = time(NULL);
  struct tm tm;
  strftime(buf, 32, "%Y-%m-%dT%H:%M:%SZ", gmtime_r(&now, &tm));
}

/* ---------- groups ---------- */

/*
** Links and attributes stay in their object's header ("compact"), not in a
** fractal heap and a B-tree: fewer structures for a kill to tear, and for a
** corrupted file to crash HDF5 1.10.8 with (its dense-link code did, on
** mutated files of ours: tests/test_h5_fuzz.c).
*/
#define COMPACT_MAX 1000

int h5_set_compact(hid_t plist) {
  return H5Pset_link_phase_change(plist, COMPACT_MAX, COMPACT_MAX - 1) < 0 ||
         H5Pset_attr_phase_change(plist, COMPACT_MAX, COMPACT_MAX - 1) < 0 ? -1 : 0;
}

hid_t h5_group_create(hid_t loc, const char *name) {
  hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE), g = -1;
  if (gcpl >= 0 && h5_set_compact(gcpl) == 0)
    g = H5Gcreate2(loc, name, H5P_DEFAULT, gcpl, H5P_DEFAULT);
  if (gcpl >= 0) H5Pclose(gcpl);
  return g;
}

/* ---------- extendible datasets ---------- */

/*
** A dataset [0][row...] unlimited along the first axis, with a "units"
** attribute. Chunks hold about 16 KiB (at most max_rows rows, at least one):
** small enough that a short run gives a small file.
*/
hid_t h5_series_create(hid_t loc, const char *name, hid_t type, int rank,
                           const hsize_t *row, const char *units, hsize_t max_rows) {
  hsize_t dims[4] = {0}, maxdims[4] = {H5S_UNLIMITED}, chunk[4];
  hsize_t rowlen = 1;
  for (int i = 1; i < rank; i++) {
    dims[i] = maxdims[i] = chunk[i] = row[i - 1];
    rowlen *= row[i - 1];
  }
  chunk[0] = 2048 / rowlen;
  if (chunk[0] > max_rows) chunk[0] = max_rows;
  if (chunk[0] < 1) chunk[0] = 1;
  hid_t d = -1;
  hid_t space = H5Screate_simple(rank, dims, maxdims);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (space >= 0 && dcpl >= 0 && H5Pset_chunk(dcpl, rank, chunk) >= 0)
    d = H5Dcreate2(loc, name, type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  if (dcpl >= 0) H5Pclose(dcpl);
  if (space >= 0) H5Sclose(space);
  if (d >= 0 && h5_attr_string(d, "units", units) < 0) {
    H5Dclose(d);
    d = -1;
  }
  return d;
}

/* The length of the record axis, or -1. */
long h5_series_len(hid_t d) {
  hsize_t dims[4];
  hid_t space = H5Dget_space(d);
  if (space < 0) return -1;
  int rank = H5Sget_simple_extent_ndims(space);
  long len = rank >= 1 && rank <= 4 && H5Sget_simple_extent_dims(space, dims, NULL) >= 0
                 ? (long)dims[0] : -1;
  H5Sclose(space);
  return len;
}

/* rows [at, at + nrows) of the record axis: the dataset's selection (and
   the matching memory space in *mspace), at most extended to at + nrows. */
static hid_t series_slab(hid_t d, hsize_t at, hsize_t nrows, int extend, hid_t *mspace) {
  hsize_t dims[4], start[4] = {0};
  hid_t fspace = H5Dget_space(d);
  if (fspace < 0) return -1;
  int rank = H5Sget_simple_extent_ndims(fspace);
  int ok = rank >= 1 && rank <= 4 && H5Sget_simple_extent_dims(fspace, dims, NULL) >= 0;
  H5Sclose(fspace);
  if (!ok) return -1;
  if (extend) {
    dims[0] = at + nrows;
    if (H5Dset_extent(d, dims) < 0) return -1;
  } else if (at > dims[0] || nrows > dims[0] - at) {
    return -1;
  }
  start[0] = at;
  dims[0] = nrows;
  fspace = H5Dget_space(d);
  *mspace = H5Screate_simple(rank, dims, NULL);
  if (fspace < 0 || *mspace < 0 ||
      H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, NULL, dims, NULL) < 0) {
    if (fspace >= 0) H5Sclose(fspace);
    if (*mspace >= 0) H5Sclose(*mspace);
    return -1;
  }
  return fspace;
}

/* Write rows [at, at + nrows), extending the dataset to at + nrows. */
int h5_series_write(hid_t d, hid_t memtype, hsize_t at, hsize_t nrows, const void *buf) {
  if (nrows == 0) return 0;
  hid_t mspace, fspace = series_slab(d, at, nrows, 1, &mspace);
  if (fspace < 0) return -1;
  herr_t rc = H5Dwrite(d, memtype, mspace, fspace, H5P_DEFAULT, buf);
  H5Sclose(mspace);
  H5Sclose(fspace);
  return rc < 0 ? -1 : 0;
}

int h5_series_read(hid_t d, hid_t memtype, hsize_t at, hsize_t nrows, void *buf) {
  if (nrows == 0) return 0;
  hid_t mspace, fspace = series_slab(d, at, nrows, 0, &mspace);
  if (fspace < 0) return -1;
  herr_t rc = H5Dread(d, memtype, mspace, fspace, H5P_DEFAULT, buf);
  H5Sclose(mspace);
  H5Sclose(fspace);
  return rc < 0 ? -1 : 0;
}

/* Cut the record axis back to len (what a killed or failed write added). */
int h5_series_truncate(hid_t d, hsize_t len) {
  hsize_t dims[4];
  hid_t space = H5Dget_space(d);
  if (space < 0) return -1;
  int rank = H5Sget_simple_extent_ndims(space);
  int ok = rank >= 1 && rank <= 4 && H5Sget_simple_extent_dims(space, dims, NULL) >= 0;
  H5Sclose(space);
  if (!ok) return -1;
  if (dims[0] <= len) return 0;
  dims[0] = len;
  return H5Dset_extent(d, dims) < 0 ? -1 : 0;
}

/* Energy datasets bend..total under group `energy` of loc. */
int h5_energy_create(hid_t loc, hid_t ids[NCOMP], rl_units u) {
  hid_t g = h5_group_create(loc, "energy");
  if (g < 0) return -1;
  int rc = 0;
  for (int c = 0; c < NCOMP && rc == 0; c++) {
    ids[c] = h5_series_create(g, h5_energy_names[c], H5T_IEEE_F64LE, 1, NULL,
                           rl_units_label(u, RL_Q_ENERGY), RECORD_ROWS);
    if (ids[c] < 0) rc = -1;
  }
  H5Gclose(g);
  return rc;
}

int h5_energy_open(hid_t loc, const char *group, hid_t ids[NCOMP]) {
  char name[64];
  for (int c = 0; c < NCOMP; c++) {
    snprintf(name, sizeof name, "%s/%s", group, h5_energy_names[c]);
    if ((ids[c] = h5_series_open(loc, name, 1, NULL, 0)) < 0) return -1;
  }
  return 0;
}

int h5_energy_append(hid_t ids[NCOMP], hsize_t rec, const rl_energy *e) {
  const double v[NCOMP] = {e->bend, e->twist, e->shear, e->stretch, e->tether, e->total};
  for (int c = 0; c < NCOMP; c++)
    if (h5_series_write(ids[c], H5T_NATIVE_DOUBLE, rec, 1, &v[c]) < 0) return -1;
  return 0;
}


int h5_flush(hid_t file, int live) {
  return live && H5Fflush(file, H5F_SCOPE_GLOBAL) < 0 ? -1 : 0;
}

long h5_attr_len(hid_t obj, const char *name) {
  if (H5Aexists(obj, name) <= 0) return -1;
  hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  hid_t space = a >= 0 ? H5Aget_space(a) : -1;
  hssize_t n = space >= 0 ? H5Sget_simple_extent_npoints(space) : -1;
  if (space >= 0) H5Sclose(space);
  if (a >= 0) H5Aclose(a);
  return n < 0 ? -1 : (long)n;
}

int h5_attr_read_string(hid_t obj, const char *name, char *buf, size_t len) {
  if (len == 0 || H5Aexists(obj, name) <= 0) return -1;
  hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  hid_t ft = a >= 0 ? H5Aget_type(a) : -1, space = a >= 0 ? H5Aget_space(a) : -1;
  int rc = -1;
  if (ft >= 0 && space >= 0 && H5Tget_class(ft) == H5T_STRING &&
      H5Sget_simple_extent_npoints(space) == 1) {
    hid_t mt = H5Tcopy(H5T_C_S1); /* in the file's character set: HDF5 converts none */
    if (mt >= 0 && H5Tset_cset(mt, H5Tget_cset(ft)) < 0) {
      H5Tclose(mt);
      mt = -1;
    }
    if (H5Tis_variable_str(ft) > 0) {
      char *s = NULL;
      if (mt >= 0 && H5Tset_size(mt, H5T_VARIABLE) >= 0 && H5Aread(a, mt, &s) >= 0 && s) {
        snprintf(buf, len, "%s", s);
        H5free_memory(s);
        rc = 0;
      }
    } else {
      size_t size = H5Tget_size(ft);
      char *s = size > 0 && size < (1u << 20) ? calloc(1, size + 1) : NULL;
      if (s && mt >= 0 && H5Tset_size(mt, size) >= 0 && H5Aread(a, mt, s) >= 0) {
        snprintf(buf, len, "%s", s);
        rc = 0;
      }
      free(s);
    }
    if (mt >= 0) H5Tclose(mt);
  }
  if (ft >= 0) H5Tclose(ft);
  if (space >= 0) H5Sclose(space);
  if (a >= 0) H5Aclose(a);
  return rc;
}

hid_t h5_series_open(hid_t loc, const char *name, int rank, const hsize_t *row, int integer) {
  if (H5Lexists(loc, name, H5P_DEFAULT) <= 0) return -1;
  hid_t d = H5Dopen2(loc, name, H5P_DEFAULT);
  if (d < 0) return -1;
  hid_t space = H5Dget_space(d), type = H5Dget_type(d), dcpl = H5Dget_create_plist(d);
  hsize_t dims[4];
  int ok = space >= 0 && type >= 0 && dcpl >= 0 && rank >= 1 && rank <= 4 &&
           H5Sget_simple_extent_ndims(space) == rank &&
           H5Sget_simple_extent_dims(space, dims, NULL) == rank &&
           H5Tget_class(type) == (integer ? H5T_INTEGER : H5T_FLOAT) && H5Tget_size(type) <= 8 &&
           /* the writer's own layout: no external raw data, no virtual dataset */
           H5Pget_layout(dcpl) == H5D_CHUNKED && H5Pget_external_count(dcpl) == 0;
  for (int i = 1; ok && i < rank; i++) ok = dims[i] == row[i - 1];
  if (dcpl >= 0) H5Pclose(dcpl);
  if (type >= 0) H5Tclose(type);
  if (space >= 0) H5Sclose(space);
  if (!ok) {
    H5Dclose(d);
    return -1;
  }
  return d;
}

static herr_t refuse_link(hid_t g, const char *name, const H5L_info_t *info, void *found) {
  (void)g;
  if (info->type == H5L_TYPE_HARD) return 0;
  snprintf(found, 256, "%s", name);
  return 1;
}

int h5_no_links_out(hid_t file, char found[256]) {
  found[0] = 0;
  herr_t rc = H5Lvisit(file, H5_INDEX_NAME, H5_ITER_NATIVE, refuse_link, found);
  if (rc < 0 && !found[0]) snprintf(found, 256, "(the file's links cannot be read)");
  return rc == 0 ? 0 : -1;
}
