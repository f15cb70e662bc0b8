/*
** The writer's HDF5 building blocks (internal to src/io): attributes,
** compact groups and chunked series unlimited along the record axis. Each
** returns -1 (or an invalid id) on failure, with HDF5's message kept for
** rl_h5_fail (io/h5read.h); the public functions turn that into rl_err codes.
*/
#ifndef RL_H5SERIES_H
#define RL_H5SERIES_H

#include <hdf5.h>

#include "step/sim.h"
#include "util/units.h"

#define NCOMP 6          /* energy components: h5_energy_names */
#define RECORD_ROWS 1024 /* at most, per chunk of a record series */
extern const char *const h5_energy_names[NCOMP];

/* Attributes, created or replaced; a scalar for rank 0. */
int h5_attr_write(hid_t obj, const char *name, hid_t type, hid_t space, const void *buf);
int h5_attr_array(hid_t obj, const char *name, hid_t type, int rank, const hsize_t *dims,
                  const void *v);
int h5_attr_doubles(hid_t obj, const char *name, const double *v, hsize_t len);
int h5_attr_double(hid_t obj, const char *name, double v);
int h5_attr_long(hid_t obj, const char *name, long long v);
int h5_attr_string(hid_t obj, const char *name, const char *s);
/* Rewritten in place (what a run's end updates): a fixed-length string, an int64. */
int h5_attr_update(hid_t obj, const char *name, hid_t type, const void *buf);
int h5_attr_reason(hid_t obj, const char *name, const char *s);
int h5_attr_count(hid_t obj, const char *name, long long v);
int h5_end_attrs(hid_t obj, const char *reason, long final_step, long records,
                 const rl_sim_stats *st);
/* len numbers as doubles; -1 if missing or of another size. */
int h5_attr_read(hid_t obj, const char *name, double *v, hssize_t len);
/* The number of values of an attribute, -1 if missing. */
long h5_attr_len(hid_t obj, const char *name);
/* A scalar string attribute (fixed or variable length), cut to len - 1 bytes. */
int h5_attr_read_string(hid_t obj, const char *name, char *buf, size_t len);
void h5_now_utc(char buf[32]);

int h5_set_compact(hid_t plist);
hid_t h5_group_create(hid_t loc, const char *name);

/* A series [0][row...] of rank 1..4 with a "units" attribute. */
hid_t h5_series_create(hid_t loc, const char *name, hid_t type, int rank, const hsize_t *row,
                       const char *units, hsize_t max_rows);
long h5_series_len(hid_t d);
/* Open the series name of loc if it is one the writer made: of the rank and
   rows given, integers or floats, chunked (no external or virtual storage);
   -1 otherwise. Reads and writes of its rows then fit their buffers. */
hid_t h5_series_open(hid_t loc, const char *name, int rank, const hsize_t *row, int integer);
/* 0 if every link in the file is a hard link; -1 with the first other one's
   name (an external or soft link) in found. */
int h5_no_links_out(hid_t file, char found[256]);
int h5_series_write(hid_t d, hid_t memtype, hsize_t at, hsize_t nrows, const void *buf);
int h5_series_read(hid_t d, hid_t memtype, hsize_t at, hsize_t nrows, void *buf);
int h5_series_truncate(hid_t d, hsize_t len);

/* The energy series bend..total under `energy` of loc. */
int h5_energy_create(hid_t loc, hid_t ids[NCOMP], rl_units u);
int h5_energy_open(hid_t loc, const char *group, hid_t ids[NCOMP]);
int h5_energy_append(hid_t ids[NCOMP], hsize_t rec, const rl_energy *e);

/* Flush the file if it is live (visible at its path). */
int h5_flush(hid_t file, int live);

#endif
