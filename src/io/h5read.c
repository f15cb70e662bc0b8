/*
** Reading HDF5 files back (h5read.h). Objects are opened by path for each
** call and closed before returning: nothing is left open on an error. A
** file reaches no other file: external links, external storage, virtual
** datasets and filter plugins are refused.
*/
#include <errno.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <hdf5.h>

#include "io/h5read.h"

struct rl_h5file {
  hid_t file;
  hid_t lapl;         /* link access: external links are not followed */
  char elink[256];    /* the target of the last external link refused */
  char path[];
};

static char first_failure[256];

static herr_t innermost(unsigned n, const H5E_error2_t *e, void *ud) {
  if (n == 0 && e->desc) snprintf(first_failure, sizeof first_failure, "%s", e->desc);
  return 0;
}

/* Called by HDF5 when one of its API calls fails. */
static herr_t note_failure(hid_t stack, void *ud) {
  if (!first_failure[0]) H5Ewalk2(stack, H5E_WALK_UPWARD, innermost, NULL);
  return 0;
}

void rl_h5_quiet(void) {
  H5Eset_auto2(H5E_DEFAULT, note_failure, NULL);
  first_failure[0] = '\0';
}

void rl_h5_detail(char *buf, size_t len) {
  if (buf && len) snprintf(buf, len, "%s", first_failure);
  first_failure[0] = '\0';
}

int rl_h5_fail(rl_err *err, const char *path, const char *fmt, ...) {
  char detail[256], msg[sizeof err->msg];
  rl_h5_detail(detail, sizeof detail);
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  const char *in = path ? " in '" : "", *p = path ? path : "", *q = path ? "'" : "";
  if (detail[0])
    rl_err_set(err, RL_EIO, "%s%s%s%s (HDF5: %s)", msg, in, p, q, detail);
  else
    rl_err_set(err, RL_EIO, "%s%s%s%s", msg, in, p, q);
  return -1;
}

/*
** {==================================================================
** A file driver that checks global heap collections before HDF5 parses them
** ===================================================================
**
** Variable-length strings live in global heap collections ("GCOL"). HDF5
** 1.10 trusts the sizes recorded in a collection: an object size larger
** than the collection makes H5HG_read copy past it, a free-space size of 0
** makes H5HG__cache_heap_deserialize loop forever. Every read of a file
** that rl_h5file_open opens goes through this thin layer over the sec2
** driver, which refuses a collection whose objects do not tile it. HDF5
** reads a collection as raw data (H5F_block_read), so it is recognised by
** its signature; a data block that starts like a collection is checked too,
** which only refuses it if it also looks like a corrupted collection.
*/

typedef struct checked_file {
  H5FD_t pub; /* first: HDF5 fills it in */
  H5FD_t *inner;
  unsigned sizeof_size; /* bytes of a length in this file (superblock) */
} checked_file;

static hid_t checked_driver = -1, sec2_fapl = -1;

static uint64_t decode_le(const unsigned char *p, unsigned n) {
  uint64_t v = 0;
  for (unsigned i = n; i-- > 0;) v = v << 8 | p[i];
  return v;
}

/* The size of lengths from a superblock at the start of a read (versions
   0 and 1: byte 14, versions 2 and 3: byte 10). */
static void note_superblock(checked_file *cf, const unsigned char *p, size_t len) {
  if (len < 16 || memcmp(p, "\211HDF\r\n\032\n", 8) != 0) return;
  unsigned size = p[8] < 2 ? p[14] : p[10];
  if (size == 2 || size == 4 || size == 8) cf->sizeof_size = size;
}

/* Whether the global heap collection at the start of p (len bytes read)
   tiles into objects as H5HG__cache_heap_deserialize walks it. */
static int collection_ok(const checked_file *cf, const unsigned char *p, size_t len) {
  const unsigned L = cf->sizeof_size;
  const size_t hdr = 8 + L, objhdr = 8 + L; /* H5HG_SIZEOF_HDR, H5HG_SIZEOF_OBJHDR */
  if (len < 5 || memcmp(p, "GCOL\1", 5) != 0 || len < hdr) return 1; /* not one */
  uint64_t size = decode_le(p + 8, L);
  if (size < 4096) return 0; /* H5HG_MINSIZE */
  if (size > len) return 1;  /* the first, speculative read: the whole one follows */
  for (uint64_t at = hdr; at + objhdr <= size;) {
    unsigned idx = p[at] | (unsigned)p[at + 1] << 8;
    uint64_t osize = decode_le(p + at + 8, L);
    if (idx > 0 && osize > size) return 0;
    uint64_t need = idx > 0 ? objhdr + ((osize + 7) & ~(uint64_t)7) : osize;
    if (need == 0 || need > size - at) return 0;
    at += need;
  }
  return 1;
}

static H5FD_t *checked_open(const char *name, unsigned flags, hid_t fapl, haddr_t maxaddr) {
  checked_file *cf = calloc(1, sizeof *cf);
  if (!cf) return NULL;
  cf->sizeof_size = 8;
  cf->inner = H5FDopen(name, flags, sec2_fapl, maxaddr);
  if (!cf->inner) {
    free(cf);
    return NULL;
  }
  return &cf->pub;
}

static herr_t checked_close(H5FD_t *f) {
  checked_file *cf = (checked_file *)f;
  herr_t rc = H5FDclose(cf->inner);
  free(cf);
  return rc;
}

static int checked_cmp(const H5FD_t *a, const H5FD_t *b) {
  return H5FDcmp(((const checked_file *)a)->inner, ((const checked_file *)b)->inner);
}

/* sec2's features, without the metadata accumulator: each read reaches
   checked_read as HDF5 asked for it. HDF5 asks the class too (f = NULL). */
static herr_t checked_query(const H5FD_t *f, unsigned long *flags) {
  if ((f ? H5FDquery(((const checked_file *)f)->inner, flags)
         : H5FDdriver_query(H5FD_SEC2, flags)) < 0)
    return -1;
  *flags &= ~(unsigned long)H5FD_FEAT_ACCUMULATE_METADATA;
  return 0;
}

static haddr_t checked_get_eoa(const H5FD_t *f, H5FD_mem_t type) {
  return H5FDget_eoa(((const checked_file *)f)->inner, type);
}

static herr_t checked_set_eoa(H5FD_t *f, H5FD_mem_t type, haddr_t addr) {
  return H5FDset_eoa(((checked_file *)f)->inner, type, addr);
}

static haddr_t checked_get_eof(const H5FD_t *f, H5FD_mem_t type) {
  return H5FDget_eof(((const checked_file *)f)->inner, type);
}

static herr_t checked_get_handle(H5FD_t *f, hid_t fapl, void **handle) {
  return H5FDget_vfd_handle(((checked_file *)f)->inner, fapl, handle);
}

static herr_t checked_read(H5FD_t *f, H5FD_mem_t type, hid_t dxpl, haddr_t addr, size_t size,
                           void *buf) {
  checked_file *cf = (checked_file *)f;
  if (H5FDread(cf->inner, type, dxpl, addr, size, buf) < 0) return -1;
  note_superblock(cf, buf, size);
  if (!collection_ok(cf, buf, size)) {
    H5Epush2(H5E_DEFAULT, __FILE__, __func__, __LINE__, H5E_ERR_CLS, H5E_HEAP, H5E_BADVALUE,
             "corrupted global heap collection at byte %llu", (unsigned long long)addr);
    return -1;
  }
  return 0;
}

static herr_t checked_write(H5FD_t *f, H5FD_mem_t type, hid_t dxpl, haddr_t addr, size_t size,
                            const void *buf) {
  return -1; /* files are opened read-only */
}

static herr_t checked_lock(H5FD_t *f, hbool_t rw) { return H5FDlock(((checked_file *)f)->inner, rw); }

static herr_t checked_unlock(H5FD_t *f) { return H5FDunlock(((checked_file *)f)->inner); }

static const H5FD_class_t checked_class = {
  .name = "rodlab_checked",
  .maxaddr = ((haddr_t)1 << 63) - 1, /* sec2's, for a 64-bit off_t */
  .fc_degree = H5F_CLOSE_WEAK,
  .open = checked_open,
  .close = checked_close,
  .cmp = checked_cmp,
  .query = checked_query,
  .get_eoa = checked_get_eoa,
  .set_eoa = checked_set_eoa,
  .get_eof = checked_get_eof,
  .get_handle = checked_get_handle,
  .read = checked_read,
  .write = checked_write,
  .lock = checked_lock,
  .unlock = checked_unlock,
  .fl_map = H5FD_FLMAP_DICHOTOMY,
};

/* Metadata read attempts of a SWMR reader before a checksum failure is an error. */
#define RL_H5_READ_ATTEMPTS 8

/* A file access property list with the checked driver, or -1. */
static hid_t checked_fapl(void) {
  if (checked_driver < 0) {
    sec2_fapl = H5Pcreate(H5P_FILE_ACCESS);
    if (sec2_fapl < 0 || H5Pset_fapl_sec2(sec2_fapl) < 0) return -1;
    checked_driver = H5FDregister(&checked_class);
    if (checked_driver < 0) return -1;
  }
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (fapl >= 0 && H5Pset_driver(fapl, checked_driver, NULL) < 0) {
    H5Pclose(fapl);
    return -1;
  }
  return fapl;
}

/* }================================================================== */

/* H5Pset_elink_cb: refuses to follow an external link, and notes where it led. */
static herr_t refuse_elink(const char *parent_file, const char *parent_group,
                           const char *child_file, const char *child_object,
                           unsigned *acc_flags, hid_t fapl, void *ud) {
  rl_h5file *f = ud;
  snprintf(f->elink, sizeof f->elink, "%s:%s", child_file, child_object);
  return -1;
}

rl_h5file *rl_h5file_open(const char *path, rl_err *err) {
  rl_h5_quiet(); /* errors come back as messages */
  H5PLset_loading_state(0); /* a file's filter must not load a library */
  size_t len = strlen(path);
  rl_h5file *f = malloc(sizeof *f + len + 1);
  if (!f) {
    rl_err_set(err, RL_EIO, "no memory to open '%s'", path);
    return NULL;
  }
  memcpy(f->path, path, len + 1);
  f->elink[0] = '\0';
  /* HDF5 would wait on a FIFO, and reports a directory by its read error */
  struct stat st;
  int found = stat(path, &st) == 0;
  if (!found || !S_ISREG(st.st_mode)) {
    if (!found && errno == ENOENT) rl_err_set(err, RL_EIO, "no file '%s'", path);
    else if (!found) rl_err_set(err, RL_EIO, "cannot open '%s': %s", path, strerror(errno));
    else if (S_ISDIR(st.st_mode)) rl_err_set(err, RL_EIO, "'%s' is a directory, not an HDF5 file", path);
    else rl_err_set(err, RL_EIO, "'%s' is not a regular file", path);
    free(f);
    return NULL;
  }
  htri_t is = H5Fis_hdf5(path);
  if (is <= 0) {
    if (is == 0) rl_err_set(err, RL_EIO, "'%s' is not an HDF5 file", path);
    else rl_h5_fail(err, f->path, "cannot open file");
    free(f);
    return NULL;
  }
  f->lapl = H5Pcreate(H5P_LINK_ACCESS);
  if (f->lapl < 0 || H5Pset_elink_cb(f->lapl, refuse_elink, f) < 0) {
    rl_h5_fail(err, f->path, "cannot open file");
    if (f->lapl >= 0) H5Pclose(f->lapl);
    free(f);
    return NULL;
  }
  /* SWMR: also a file that a run is writing, or that a killed run left; a
     metadata checksum that stays wrong (a damaged file) is an error after a
     few attempts, not HDF5's default hundred with growing sleeps */
  hid_t fapl = checked_fapl();
  if (fapl >= 0 && H5Pset_metadata_read_attempts(fapl, RL_H5_READ_ATTEMPTS) < 0) {
    H5Pclose(fapl);
    fapl = -1;
  }
  f->file = fapl < 0 ? -1 : H5Fopen(path, H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, fapl);
  if (fapl >= 0) H5Pclose(fapl);
  if (f->file < 0) {
    rl_h5_fail(err, f->path, "cannot open file");
    H5Pclose(f->lapl);
    free(f);
    return NULL;
  }
  return f;
}

void rl_h5file_close(rl_h5file *f) {
  if (!f) return;
  H5Fclose(f->file);
  H5Pclose(f->lapl);
  free(f);
}

const char *rl_h5file_path(const rl_h5file *f) { return f->path; }

/* Whether every link along path exists: H5Lexists on "/a/b" fails, rather
   than answering no, when "/a" is missing. */
static int path_exists(rl_h5file *f, const char *path) {
  char buf[1024];
  size_t len = strlen(path);
  if (len == 0 || len >= sizeof buf) return 0;
  memcpy(buf, path, len + 1);
  for (char *p = buf + 1; ; p++) {
    if (*p == '/' || *p == '\0') {
      char c = *p;
      *p = '\0';
      if (p > buf && p[-1] != '/' && H5Lexists(f->file, buf, f->lapl) <= 0) {
        rl_h5_detail(NULL, 0); /* a missing link is an answer, not an error */
        return 0;
      }
      *p = c;
      if (c == '\0') return 1;
    }
  }
}

/* The message of a failed open: a refused external link says so. */
static int open_failed(rl_h5file *f, const char *path, const char *what, rl_err *err) {
  if (f->elink[0]) {
    rl_h5_detail(NULL, 0);
    rl_err_set(err, RL_EIO, "%s '%s' in '%s' is an external link (to %s): not followed", what,
               path, f->path, f->elink);
    f->elink[0] = '\0';
    return -1;
  }
  return rl_h5_fail(err, f->path, "cannot open %s '%s'", what, path);
}

static hid_t open_object(rl_h5file *f, const char *path, const char *what,
                         rl_err *err) {
  rl_h5_detail(NULL, 0); /* each call reports its own failures */
  f->elink[0] = '\0';
  if (strcmp(path, "/") != 0 && !path_exists(f, path)) {
    if (f->elink[0]) return open_failed(f, path, what, err);
    rl_err_set(err, RL_EIO, "no %s '%s' in '%s'", what, path, f->path);
    return -1;
  }
  hid_t o = H5Oopen(f->file, path, f->lapl);
  if (o < 0) open_failed(f, path, what, err);
  return o;
}

/* A dataset whose values are in another file (external storage, a virtual
   dataset) is refused: reading it would read that file. */
static int stored_here(rl_h5file *f, hid_t d, const char *path, rl_err *err) {
  hid_t dcpl = H5Dget_create_plist(d);
  if (dcpl < 0) return rl_h5_fail(err, f->path, "cannot read the layout of '%s'", path);
  H5D_layout_t layout = H5Pget_layout(dcpl);
  int external = H5Pget_external_count(dcpl);
  H5Pclose(dcpl);
  if (layout < 0 || external < 0)
    return rl_h5_fail(err, f->path, "cannot read the layout of '%s'", path);
  if (layout == H5D_VIRTUAL || external > 0) {
    rl_err_set(err, RL_EIO, "dataset '%s' in '%s' keeps its values in other files (%s): "
               "not read", path, f->path, layout == H5D_VIRTUAL ? "a virtual dataset"
               : "external storage");
    return -1;
  }
  return 0;
}

static hid_t open_kind(rl_h5file *f, const char *path, H5I_type_t type,
                       const char *what, rl_err *err) {
  hid_t o = open_object(f, path, what, err);
  if (o >= 0 && H5Iget_type(o) != type) {
    H5Oclose(o);
    rl_err_set(err, RL_EIO, "'%s' in '%s' is not a %s", path, f->path, what);
    return -1;
  }
  if (o >= 0 && type == H5I_DATASET && stored_here(f, o, path, err) < 0) {
    H5Oclose(o);
    return -1;
  }
  return o;
}

long rl_h5file_records(rl_h5file *f) {
  int rank;
  size_t dims[RL_H5_MAXRANK];
  rl_err err;
  if (!path_exists(f, "/time") ||
      rl_h5file_dims(f, "/time", &rank, dims, &err) < 0 || rank != 1) {
    rl_h5_detail(NULL, 0);
    return -1;
  }
  return (long)dims[0];
}

/* Members. */

int rl_h5file_nmembers(rl_h5file *f, const char *group, size_t *count,
                       rl_err *err) {
  hid_t g = open_kind(f, group, H5I_GROUP, "group", err);
  if (g < 0) return -1;
  H5G_info_t info;
  herr_t rc = H5Gget_info(g, &info);
  H5Oclose(g);
  if (rc < 0) return rl_h5_fail(err, f->path, "cannot list group '%s'", group);
  *count = (size_t)info.nlinks;
  return 0;
}

long rl_h5file_member(rl_h5file *f, const char *group, size_t idx, char *name,
                      size_t namelen, int *kind, rl_err *err) {
  hid_t g = open_kind(f, group, H5I_GROUP, "group", err);
  if (g < 0) return -1;
  ssize_t len = H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, idx,
                                   name, namelen, f->lapl);
  hid_t o = len < 0 || !kind ? -1 :
            H5Oopen_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, idx, f->lapl);
  H5Oclose(g);
  if (len < 0) return rl_h5_fail(err, f->path, "no member %zu of group '%s'", idx, group);
  if (kind) {
    if (o < 0) {
      *kind = RL_H5_OTHER; /* a dangling link */
      rl_h5_detail(NULL, 0);
    } else {
      H5I_type_t t = H5Iget_type(o);
      *kind = t == H5I_GROUP ? RL_H5_GROUP : t == H5I_DATASET ? RL_H5_DATASET : RL_H5_OTHER;
      H5Oclose(o);
    }
  }
  return (long)len;
}

/* Datasets. */

static int numeric_class(hid_t type) {
  H5T_class_t c = H5Tget_class(type);
  return c == H5T_INTEGER || c == H5T_FLOAT;
}

/* Whether the product of the dims, in doubles, has a size in bytes. */
static int fits_in_memory(int rank, const hsize_t *dims) {
  hsize_t count = 1;
  for (int i = 0; i < rank; i++)
    if (dims[i] == 0) return 1; /* no values at all */
  for (int i = 0; i < rank; i++) {
    if (dims[i] > SIZE_MAX / sizeof(double) / count) return 0;
    count *= dims[i];
  }
  return 1;
}

/*
** Whether the file stores the claimed values of dataset d: a shape costs
** nothing to claim (a chunked dataset's chunks are written when they get
** values, a contiguous one's storage when it is written), and HDF5 hands
** out its fill value for what is not stored. Values stored are at most the
** storage's bytes over the type's size (contiguous, compact) or the
** allocated chunks times the values of a chunk (chunked, whatever its
** filters). A chunked dataset may claim one chunk more, of at most
** UNSTORED_MAX values: the one a killed run was writing.
*/
#define UNSTORED_MAX ((hsize_t)1 << 17)

static int stored(rl_h5file *f, hid_t d, hid_t type, hid_t space, const char *path,
                  hsize_t claimed, rl_err *err) {
  if (claimed == 0) return 0;
  hid_t dcpl = H5Dget_create_plist(d);
  H5D_layout_t layout = dcpl < 0 ? H5D_LAYOUT_ERROR : H5Pget_layout(dcpl);
  hsize_t held = 0, chunk[H5S_MAX_RANK], nchunks;
  int rc = 0;
  if (layout == H5D_CHUNKED) {
    int r = H5Pget_chunk(dcpl, H5S_MAX_RANK, chunk);
    hsize_t per_chunk = 1;
    for (int i = 0; i < r; i++) per_chunk *= chunk[i]; /* HDF5 caps a chunk at 4 GiB */
    /* no overflow: each of the chunks counted is in the file */
    if (r < 0 || H5Dget_num_chunks(d, space, &nchunks) < 0) rc = -1;
    else held = nchunks * per_chunk + (per_chunk < UNSTORED_MAX ? per_chunk : UNSTORED_MAX);
  } else if (layout == H5D_CONTIGUOUS || layout == H5D_COMPACT) {
    size_t size = H5Tget_size(type);
    held = size ? H5Dget_storage_size(d) / size : 0;
  } else {
    rc = -1;
  }
  if (dcpl >= 0) H5Pclose(dcpl);
  if (rc < 0) return rl_h5_fail(err, f->path, "cannot read the storage of '%s'", path);
  if (claimed > held) {
    rl_err_set(err, RL_EIO, "dataset '%s' in '%s' claims %llu values but stores at most %llu: "
               "not read", path, f->path, (unsigned long long)claimed, (unsigned long long)held);
    return -1;
  }
  return 0;
}

/* The product of the dims (fits_in_memory checked that it does not wrap). */
static hsize_t npoints(int rank, const hsize_t *dims) {
  hsize_t n = 1;
  for (int i = 0; i < rank; i++) n *= dims[i];
  return n;
}

int rl_h5file_dims(rl_h5file *f, const char *dataset, int *rank,
                   size_t dims[RL_H5_MAXRANK], rl_err *err) {
  hid_t d = open_kind(f, dataset, H5I_DATASET, "dataset", err);
  if (d < 0) return -1;
  hid_t type = H5Dget_type(d), space = H5Dget_space(d);
  int rc = -1, r = space < 0 ? -1 : H5Sget_simple_extent_ndims(space);
  hsize_t h[RL_H5_MAXRANK];
  if (type < 0 || r < 0)
    rl_h5_fail(err, f->path, "cannot read the shape of '%s'", dataset);
  else if (!numeric_class(type))
    rl_err_set(err, RL_EIO, "dataset '%s' in '%s' is not numeric", dataset, f->path);
  else if (r > RL_H5_MAXRANK)
    rl_err_set(err, RL_EIO, "dataset '%s' in '%s' has rank %d, more than %d", dataset,
             f->path, r, RL_H5_MAXRANK);
  else if (H5Sget_simple_extent_dims(space, h, NULL) < 0)
    rl_h5_fail(err, f->path, "cannot read the shape of '%s'", dataset);
  else if (!fits_in_memory(r, h))
    rl_err_set(err, RL_EIO, "dataset '%s' in '%s' has more values than memory can hold",
               dataset, f->path);
  else if (stored(f, d, type, space, dataset, npoints(r, h), err) < 0)
    ;
  else {
    *rank = r;
    for (int i = 0; i < r; i++) dims[i] = (size_t)h[i];
    rc = 0;
  }
  if (space >= 0) H5Sclose(space);
  if (type >= 0) H5Tclose(type);
  H5Dclose(d);
  return rc;
}

int rl_h5file_read(rl_h5file *f, const char *dataset, double *buf, size_t count,
                   rl_err *err) {
  int rank;
  size_t dims[RL_H5_MAXRANK], total = 1;
  if (rl_h5file_dims(f, dataset, &rank, dims, err) < 0) return -1;
  for (int i = 0; i < rank; i++) total *= dims[i];
  if (total != count) {
    rl_err_set(err, RL_EIO, "dataset '%s' in '%s' has %zu values, not %zu", dataset,
             f->path, total, count);
    return -1;
  }
  if (count == 0) return 0;
  hid_t d = open_kind(f, dataset, H5I_DATASET, "dataset", err);
  if (d < 0) return -1;
  herr_t rc = H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
  H5Dclose(d);
  return rc < 0 ? rl_h5_fail(err, f->path, "cannot read dataset '%s'", dataset) : 0;
}

int rl_h5file_is_integer(rl_h5file *f, const char *dataset, rl_err *err) {
  hid_t d = open_kind(f, dataset, H5I_DATASET, "dataset", err);
  if (d < 0) return -1;
  hid_t type = H5Dget_type(d);
  H5Dclose(d);
  if (type < 0) return rl_h5_fail(err, f->path, "cannot read the type of '%s'", dataset);
  int is = H5Tget_class(type) == H5T_INTEGER;
  H5Tclose(type);
  return is;
}

int rl_h5file_is_string(rl_h5file *f, const char *dataset, rl_err *err) {
  hid_t d = open_kind(f, dataset, H5I_DATASET, "dataset", err);
  if (d < 0) return -1;
  hid_t type = H5Dget_type(d);
  H5Dclose(d);
  if (type < 0) return rl_h5_fail(err, f->path, "cannot read the type of '%s'", dataset);
  int is = H5Tget_class(type) == H5T_STRING;
  H5Tclose(type);
  return is;
}

#define STRINGS_MAX ((size_t)1 << 30) /* bytes of one string dataset read */

/* Copies string s (at most len bytes, to a NUL) as number i, or counts it. */
static int put_string(const char *s, size_t len, size_t i, char *text, size_t text_cap,
                      size_t *ends, size_t ends_cap, size_t *total) {
  size_t k = s ? strnlen(s, len) : 0;
  if (k > STRINGS_MAX - *total) return -1;
  if (text) {
    if (i >= ends_cap || *total + k > text_cap) return -1;
    memcpy(text + *total, s, k);
    ends[i] = *total + k;
  }
  *total += k;
  return 0;
}

int rl_h5file_strings(rl_h5file *f, const char *dataset, char *text, size_t text_cap,
                      size_t *ends, size_t ends_cap, size_t *n, size_t *total, rl_err *err) {
  hid_t d = open_kind(f, dataset, H5I_DATASET, "dataset", err);
  if (d < 0) return -1;
  hid_t type = H5Dget_type(d), space = H5Dget_space(d), mem = -1;
  int rc = -1, rank = space < 0 ? -1 : H5Sget_simple_extent_ndims(space);
  hsize_t dim = 1;
  void *buf = NULL;
  *total = 0;
  if (type < 0 || rank < 0 || (rank == 1 && H5Sget_simple_extent_dims(space, &dim, NULL) < 0)) {
    rl_h5_fail(err, f->path, "cannot read the shape of '%s'", dataset);
    goto done;
  }
  if (H5Tget_class(type) != H5T_STRING || rank > 1) {
    rl_err_set(err, RL_EIO, "dataset '%s' in '%s' is not a list of strings", dataset, f->path);
    goto done;
  }
  const int vlen = H5Tis_variable_str(type) > 0;
  const size_t size = vlen ? sizeof(char *) : H5Tget_size(type);
  if (size == 0 || dim > STRINGS_MAX / size) {
    rl_err_set(err, RL_EIO, "dataset '%s' in '%s' holds more than %zu bytes of strings", dataset,
               f->path, STRINGS_MAX);
    goto done;
  }
  if (stored(f, d, type, space, dataset, dim, err) < 0) goto done;
  *n = (size_t)dim;
  if (dim == 0) {
    rc = 0;
    goto done;
  }
  /* the file's character set: HDF5 converts none of ASCII and UTF-8 to the other */
  if ((mem = H5Tcopy(H5T_C_S1)) < 0 || H5Tset_size(mem, vlen ? H5T_VARIABLE : size) < 0 ||
      H5Tset_cset(mem, H5Tget_cset(type)) < 0 ||
      (!vlen && H5Tset_strpad(mem, H5T_STR_NULLPAD) < 0) || /* a full string keeps its last byte */
      !(buf = calloc((size_t)dim, size)) ||
      H5Dread(d, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0) {
    rl_h5_fail(err, f->path, "cannot read dataset '%s'", dataset);
    if (buf && vlen) H5Dvlen_reclaim(mem, space, H5P_DEFAULT, buf);
    goto done;
  }
  rc = 0;
  for (size_t i = 0; rc == 0 && i < (size_t)dim; i++)
    rc = vlen ? put_string(((char **)buf)[i], STRINGS_MAX, i, text, text_cap, ends, ends_cap,
                           total)
              : put_string((char *)buf + i * size, size, i, text, text_cap, ends, ends_cap,
                           total);
  if (rc)
    rl_err_set(err, RL_EIO, "dataset '%s' in '%s' %s", dataset, f->path,
               text ? "changed while it was read" : "holds more than 1 GiB of strings");
  if (vlen) H5Dvlen_reclaim(mem, space, H5P_DEFAULT, buf);
done:
  free(buf);
  if (mem >= 0) H5Tclose(mem);
  if (space >= 0) H5Sclose(space);
  if (type >= 0) H5Tclose(type);
  H5Dclose(d);
  return rc;
}

/*
** {==================================================================
** Names in one pass
** ===================================================================
**
** rl_h5file_member and rl_h5file_attr_name look their name up by index,
** and HDF5 sorts every name of the group or object for each lookup: 3000
** parameters listed one by one cost 3000 sorts. These list all names (and
** kinds) in one walk over the names in order.
*/

typedef struct name_walk {
  rl_h5file *f;
  char *text;
  size_t text_cap, *ends, ends_cap, n, total;
  int *kinds;
  int failed; /* a capacity or size limit was exceeded */
} name_walk;

static int walk_put(name_walk *w, const char *name) {
  if (put_string(name, STRINGS_MAX, w->n, w->text, w->text_cap, w->ends, w->ends_cap,
                 &w->total) < 0) {
    w->failed = 1;
    return -1;
  }
  w->n++;
  return 0;
}

/* H5Literate's callback: the name and, if asked for, what it links to
   (RL_H5_OTHER for a dangling or an external link, which is not followed). */
static herr_t walk_link(hid_t g, const char *name, const H5L_info_t *info, void *ud) {
  name_walk *w = ud;
  if (w->text && w->kinds && w->n < w->ends_cap) {
    hid_t o = H5Oopen(g, name, w->f->lapl);
    H5I_type_t t = o < 0 ? H5I_BADID : H5Iget_type(o);
    w->kinds[w->n] = t == H5I_GROUP ? RL_H5_GROUP : t == H5I_DATASET ? RL_H5_DATASET : RL_H5_OTHER;
    if (o >= 0) H5Oclose(o);
  }
  return walk_put(w, name) < 0 ? -1 : 0;
}

static herr_t walk_attr(hid_t loc, const char *name, const H5A_info_t *info, void *ud) {
  return walk_put(ud, name) < 0 ? -1 : 0;
}

static int walk_names(rl_h5file *f, const char *obj, int links, char *text, size_t text_cap,
                      size_t *ends, int *kinds, size_t ends_cap, size_t *n, size_t *total,
                      rl_err *err) {
  hid_t o = links ? open_kind(f, obj, H5I_GROUP, "group", err)
                  : open_object(f, obj, "object", err);
  if (o < 0) return -1;
  name_walk w = {f, text, text_cap, ends, ends_cap, 0, 0, kinds, 0};
  hsize_t idx = 0;
  herr_t rc = links ? H5Literate(o, H5_INDEX_NAME, H5_ITER_INC, &idx, walk_link, &w)
                    : H5Aiterate2(o, H5_INDEX_NAME, H5_ITER_INC, &idx, walk_attr, &w);
  H5Oclose(o);
  const char *what = links ? "members" : "attributes";
  if (w.failed) {
    rl_h5_detail(NULL, 0);
    rl_err_set(err, RL_EIO, "the names of the %s of '%s' in '%s' %s", what, obj, f->path,
               text ? "changed while they were read" : "take more than 1 GiB");
    return -1;
  }
  if (rc < 0) return rl_h5_fail(err, f->path, "cannot list the %s of '%s'", what, obj);
  rl_h5_detail(NULL, 0); /* a link not followed is a kind, not an error */
  *n = w.n;
  *total = w.total;
  return 0;
}

int rl_h5file_member_names(rl_h5file *f, const char *group, char *text, size_t text_cap,
                           size_t *ends, int *kinds, size_t ends_cap, size_t *n, size_t *total,
                           rl_err *err) {
  return walk_names(f, group, 1, text, text_cap, ends, kinds, ends_cap, n, total, err);
}

int rl_h5file_attr_names(rl_h5file *f, const char *obj, char *text, size_t text_cap,
                         size_t *ends, size_t ends_cap, size_t *n, size_t *total, rl_err *err) {
  return walk_names(f, obj, 0, text, text_cap, ends, NULL, ends_cap, n, total, err);
}

/* }================================================================== */

/* Attributes. */

static herr_t count_attr(hid_t loc, const char *name, const H5A_info_t *info, void *ud) {
  (*(size_t *)ud)++;
  return 0;
}

int rl_h5file_nattrs(rl_h5file *f, const char *obj, size_t *count, rl_err *err) {
  hid_t o = open_object(f, obj, "object", err);
  if (o < 0) return -1;
  hsize_t idx = 0;
  *count = 0;
  herr_t rc = H5Aiterate2(o, H5_INDEX_NAME, H5_ITER_INC, &idx, count_attr, count);
  H5Oclose(o);
  return rc < 0 ? rl_h5_fail(err, f->path, "cannot list the attributes of '%s'", obj) : 0;
}

long rl_h5file_attr_name(rl_h5file *f, const char *obj, size_t idx, char *name,
                         size_t namelen, rl_err *err) {
  hid_t o = open_object(f, obj, "object", err);
  if (o < 0) return -1;
  ssize_t len = H5Aget_name_by_idx(o, ".", H5_INDEX_NAME, H5_ITER_INC, idx, name,
                                   namelen, f->lapl);
  H5Oclose(o);
  if (len < 0) return rl_h5_fail(err, f->path, "no attribute %zu of '%s'", idx, obj);
  return (long)len;
}

static hid_t open_attr(rl_h5file *f, const char *obj, const char *name, rl_err *err) {
  hid_t o = open_object(f, obj, "object", err);
  if (o < 0) return -1;
  htri_t has = H5Aexists(o, name);
  hid_t a = has > 0 ? H5Aopen(o, name, H5P_DEFAULT) : -1;
  H5Oclose(o);
  if (has == 0) {
    rl_err_set(err, RL_EIO, "no attribute '%s' on '%s' in '%s'", name, obj, f->path);
    return -1;
  }
  if (a < 0) rl_h5_fail(err, f->path, "cannot open attribute '%s' of '%s'", name, obj);
  return a;
}

/*
** A string attribute, fixed-length or variable-length (as h5py writes
** them), as a malloc'd NUL-terminated copy; scalar or a single element.
*/
static char *read_string(hid_t a) {
  hid_t type = H5Aget_type(a), space = H5Aget_space(a);
  char *s = NULL;
  if (type >= 0 && space >= 0 && H5Sget_simple_extent_npoints(space) == 1) {
    if (H5Tis_variable_str(type) > 0) {
      /* the file's type as memory type: HDF5 does not convert character sets */
      hid_t mem = H5Tcopy(type);
      char *v = NULL;
      if (mem >= 0 && H5Aread(a, mem, &v) >= 0) {
        s = malloc(v ? strlen(v) + 1 : 1);
        if (s) strcpy(s, v ? v : "");
        H5free_memory(v);
      }
      if (mem >= 0) H5Tclose(mem);
    } else {
      size_t size = H5Tget_size(type);
      s = size ? malloc(size + 1) : NULL;
      hid_t mem = s ? H5Tcopy(type) : -1;
      if (mem >= 0 && H5Aread(a, mem, s) >= 0) {
        s[size] = '\0';
      } else {
        free(s);
        s = NULL;
      }
      if (mem >= 0) H5Tclose(mem);
    }
  }
  if (space >= 0) H5Sclose(space);
  if (type >= 0) H5Tclose(type);
  return s;
}

int rl_h5file_attr_info(rl_h5file *f, const char *obj, const char *name, int *kind,
                        size_t *len, rl_err *err) {
  hid_t a = open_attr(f, obj, name, err);
  if (a < 0) return -1;
  int rc = 0;
  hid_t type = H5Aget_type(a), space = H5Aget_space(a);
  hssize_t npoints = space >= 0 ? H5Sget_simple_extent_npoints(space) : -1;
  if (type >= 0 && numeric_class(type) &&
      (npoints < 0 || (uint64_t)npoints > SIZE_MAX / sizeof(double))) {
    rc = rl_h5_fail(err, f->path, "attribute '%s' of '%s' has no readable size", name, obj);
  } else if (type >= 0 && numeric_class(type)) {
    *kind = H5Tget_class(type) == H5T_INTEGER ? RL_H5_INTEGER : RL_H5_NUMBER;
    *len = (size_t)npoints;
  } else if (type >= 0 && H5Tget_class(type) == H5T_STRING) {
    char *s = read_string(a);
    if (s) {
      *kind = RL_H5_STRING;
      *len = strlen(s);
      free(s);
    } else {
      rc = rl_h5_fail(err, f->path, "cannot read string attribute '%s' of '%s'", name, obj);
    }
  } else {
    rc = rl_h5_fail(err, f->path, "attribute '%s' of '%s' is neither numbers nor a string",
              name, obj);
  }
  if (space >= 0) H5Sclose(space);
  if (type >= 0) H5Tclose(type);
  H5Aclose(a);
  return rc;
}

int rl_h5file_attr_numbers(rl_h5file *f, const char *obj, const char *name,
                           double *buf, size_t len, rl_err *err) {
  int kind;
  size_t have;
  if (rl_h5file_attr_info(f, obj, name, &kind, &have, err) < 0) return -1;
  if (kind == RL_H5_STRING || have != len) {
    rl_err_set(err, RL_EIO, "attribute '%s' of '%s' in '%s' is not %zu number%s", name,
             obj, f->path, len, len == 1 ? "" : "s");
    return -1;
  }
  hid_t a = open_attr(f, obj, name, err);
  if (a < 0) return -1;
  herr_t rc = len ? H5Aread(a, H5T_NATIVE_DOUBLE, buf) : 0;
  H5Aclose(a);
  return rc < 0 ? rl_h5_fail(err, f->path, "cannot read attribute '%s' of '%s'", name, obj) : 0;
}

int rl_h5file_attr_string(rl_h5file *f, const char *obj, const char *name,
                          char *buf, size_t buflen, rl_err *err) {
  hid_t a = open_attr(f, obj, name, err);
  if (a < 0) return -1;
  char *s = read_string(a);
  H5Aclose(a);
  if (!s) {
    rl_err_set(err, RL_EIO, "attribute '%s' of '%s' in '%s' is not a string", name, obj,
             f->path);
    rl_h5_detail(NULL, 0);
    return -1;
  }
  size_t len = strlen(s);
  int rc = 0;
  if (len + 1 > buflen) {
    rl_err_set(err, RL_EIO, "attribute '%s' of '%s' in '%s' needs %zu bytes, not %zu",
             name, obj, f->path, len + 1, buflen);
    rc = -1;
  } else {
    memcpy(buf, s, len + 1);
  }
  free(s);
  return rc;
}
