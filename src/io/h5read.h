/*
** Reading rodlab output files (or any HDF5 file) back: members of a group,
** numeric datasets as doubles, attributes as numbers or strings. The caller
** owns every buffer, so a binding can use memory it manages itself. Every
** function returns 0 (or a length) on success and -1 with a message naming
** the file and the object in err. A file is not trusted: it reaches no
** other file (external links, external storage and virtual datasets are
** refused, filter plugins are not loaded), and its global heap collections
** are checked before HDF5 parses them (docs/output.md, "Corrupted and crafted files").
*/
#ifndef RL_H5READ_H
#define RL_H5READ_H

#include <stddef.h>

#include "util/err.h"

#define RL_H5_MAXRANK 8

typedef struct rl_h5file rl_h5file;

enum { RL_H5_GROUP, RL_H5_DATASET, RL_H5_OTHER };
enum { RL_H5_NUMBER, RL_H5_INTEGER, RL_H5_STRING };

rl_h5file *rl_h5file_open(const char *path, rl_err *err);
void rl_h5file_close(rl_h5file *f); /* f may be NULL */
const char *rl_h5file_path(const rl_h5file *f);
/* Completed output records: the length of /time, or -1 if there is none. */
long rl_h5file_records(rl_h5file *f);

/* Members of a group, in name order. rl_h5file_member copies the name of
   member idx into name (at most namelen bytes, NUL-terminated) and returns
   its full length, like snprintf; kind may be NULL. */
int rl_h5file_nmembers(rl_h5file *f, const char *group, size_t *count,
                       rl_err *err);
long rl_h5file_member(rl_h5file *f, const char *group, size_t idx, char *name,
                      size_t namelen, int *kind, rl_err *err);

/*
** All the names of a group's members (an object's attributes), in name
** order, in one pass, by the conventions of rl_h5file_strings: with text
** NULL, *n gets their count and *total their bytes; otherwise name i ends at
** ends[i] in text and, for members, kinds[i] (kinds may be NULL) is its
** kind. Looking names up one by one (rl_h5file_member, rl_h5file_attr_name)
** makes HDF5 sort all of them for each one.
*/
int rl_h5file_member_names(rl_h5file *f, const char *group, char *text, size_t text_cap,
                           size_t *ends, int *kinds, size_t ends_cap, size_t *n, size_t *total,
                           rl_err *err);
int rl_h5file_attr_names(rl_h5file *f, const char *obj, char *text, size_t text_cap,
                         size_t *ends, size_t ends_cap, size_t *n, size_t *total, rl_err *err);

/* Shape of a numeric dataset (rank 0 for a scalar) and its contents as
   doubles, row-major; count must be the product of the dims. A shape whose
   product, in doubles, has no size in bytes is refused: the product of the
   dims of a shape rl_h5file_dims returns does not wrap. So is a shape that
   claims more values than the file stores (unwritten chunks or storage,
   beyond the one chunk a killed run may not have written): a small file
   cannot make a reader allocate what it does not hold. */
int rl_h5file_dims(rl_h5file *f, const char *dataset, int *rank,
                   size_t dims[RL_H5_MAXRANK], rl_err *err);
int rl_h5file_read(rl_h5file *f, const char *dataset, double *buf, size_t count,
                   rl_err *err);
/* 1 if the dataset stores integers (still read as doubles), 0 if not. */
int rl_h5file_is_integer(rl_h5file *f, const char *dataset, rl_err *err);
/* 1 if the dataset stores strings (fixed or variable length), 0 if not. */
int rl_h5file_is_string(rl_h5file *f, const char *dataset, rl_err *err);
/*
** The strings of a scalar or 1-D string dataset. With text NULL, *n gets
** their count and *total the bytes they need (at most 1 GiB). Otherwise
** the strings are written one after another into text (text_cap bytes),
** string i ending at ends[i] (ends_cap entries), and *n, *total are set
** again; a file that grew between the two calls beyond the capacities is an
** error. Embedded NULs end a string. Nothing of HDF5's is left allocated.
*/
int rl_h5file_strings(rl_h5file *f, const char *dataset, char *text, size_t text_cap,
                      size_t *ends, size_t ends_cap, size_t *n, size_t *total, rl_err *err);

/* Attributes of a group or dataset, in name order (same conventions). */
int rl_h5file_nattrs(rl_h5file *f, const char *obj, size_t *count, rl_err *err);
long rl_h5file_attr_name(rl_h5file *f, const char *obj, size_t idx, char *name,
                         size_t namelen, rl_err *err);
/* kind RL_H5_NUMBER or RL_H5_INTEGER (stored as integers): len numbers;
   RL_H5_STRING: a string of len bytes. */
int rl_h5file_attr_info(rl_h5file *f, const char *obj, const char *name, int *kind,
                        size_t *len, rl_err *err);
int rl_h5file_attr_numbers(rl_h5file *f, const char *obj, const char *name,
                           double *buf, size_t len, rl_err *err);
/* buflen must be at least len + 1 from rl_h5file_attr_info. */
int rl_h5file_attr_string(rl_h5file *f, const char *obj, const char *name,
                          char *buf, size_t buflen, rl_err *err);

/*
** HDF5's own errors, shared with the writer (h5out.c). rl_h5_quiet stops
** HDF5 printing its error stack and keeps instead the most specific message
** of the first HDF5 call that fails afterwards; rl_h5_detail copies that
** message into buf ("" if none; buf may be NULL) and forgets it.
*/
void rl_h5_quiet(void);
void rl_h5_detail(char *buf, size_t len);
/* A failed HDF5 call's message: fmt, " in 'path'" (unless path is NULL)
   and HDF5's own message, if any, as RL_EIO. Returns -1. */
int rl_h5_fail(rl_err *err, const char *path, const char *fmt, ...) RL_PRINTF(3, 4);

#endif
