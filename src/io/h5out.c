/*
** HDF5 output of a run (layout and guarantees in docs/output.md).
**
** Every series is a chunked dataset, unlimited along the record axis. A
** record is written in two flushed phases: first every rod dataset, the
** energies and /step, then /time. The length of /time is the commit: a
** record below it is complete in every dataset, whenever the writer died.
** The parameter log (/rodK/changes) commits the same way on its /step.
**
** The file is written in SWMR mode (HDF5 1.10 format), so that readers can
** open it while it grows. HDF5's own file locks are off in the writer: a
** lock of rodlab's own (an open file description lock, which HDF5 closing
** its descriptors does not release) keeps a second writer out, and is taken
** before HDF5 touches the file. A new file is built as path.part and renamed
** into place once its skeleton is on disk.
*/
#define _GNU_SOURCE /* F_OFD_SETLK, renameat2 */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <hdf5.h>

#include "io/h5out.h"
#include "io/h5read.h"
#include "version.h"

#define NCOMP 6 /* energy components, in this order */
#define RECORD_ROWS 1024 /* at most, per chunk of a record series */
#define CHANGE_ROWS 16   /* per chunk of the parameter log: changes are rare */
static const char *const energy_names[NCOMP] = {
  "bend", "twist", "shear", "stretch", "tether", "total"
};
static const char *const mode_names[3] = {"new", "overwrite", "append"};
#define NWORK 6 /* the /work series, in this order */
static const char *const work_names[NWORK] = {
  "load_power", "motor_power", "dissipation", "load_work", "motor_work", "contact_energy"
};
static const rl_quantity work_quantities[NWORK] = {
  RL_Q_POWER, RL_Q_POWER, RL_Q_POWER, RL_Q_ENERGY, RL_Q_ENERGY, RL_Q_ENERGY
};
/* What meta->record adds per rod (RL_H5_PARTS: the first five, RL_H5_FORCES:
   the last two), and their quantities. */
#define NMORE 7
static const char *const more_names[NMORE] = {
  "velocities_force", "velocities_torque", "angular_velocities", "angular_velocities_force",
  "angular_velocities_torque", "forces", "torques"
};
static const rl_quantity more_quantities[NMORE] = {
  RL_Q_VELOCITY, RL_Q_VELOCITY, RL_Q_ANGULAR_VELOCITY, RL_Q_ANGULAR_VELOCITY,
  RL_Q_ANGULAR_VELOCITY, RL_Q_FORCE, RL_Q_TORQUE
};
static const char *const power_names[3] = {"total", "force", "torque"};
/* /reactions, one row per clamp per record */
#define NREACT 5
static const char *const react_names[NREACT] = {"force", "torque", "motor_torque", "rate",
                                                "power"};
/* The codes of /rodK/changes/omega_kind, by rl_omega_kind. */
static const char *const kind_names[3] = {"const", "helical-wave", "lua-function"};

/* The parameters of a rod that a run may change, as logged. */
typedef struct rod_params {
  rl_moduli mod;
  int kind;          /* rl_omega_kind */
  double omega[3];   /* RL_OMEGA_CONST, else NaN */
  double wave[4];    /* kappa1, kappa2, tau, sigma for RL_OMEGA_WAVE, else NaN */
  size_t ntethers;
  rl_tether *tethers;
} rod_params;

/* /rodK/changes: one row per change; tether rows concatenated. */
enum { CH_STEP, CH_MODULI, CH_KIND, CH_OMEGA, CH_WAVE, CH_NTETHERS, CH_NODE, CH_STIFFNESS,
       CH_ANCHOR, NCH };

typedef struct rod_out {
  size_t n;
  hid_t positions, frames, velocities, segment_energy;
  hid_t energy[NCOMP];
  hid_t more[NMORE]; /* meta->record's, or -1 */
  hid_t ch[NCH];
  long changes, tether_rows; /* rows committed */
  rod_params last;           /* the parameters of the last row */
  unsigned long version;     /* the rod's version at the last check */
  double *eseg; /* scratch: n-1 segments x (bend, twist, shear, stretch) */
} rod_out;

struct rl_h5 {
  hid_t file, run; /* the file and this run's group /runs/K */
  char *path;
  char *part;      /* the file being built, until it is renamed to path */
  int lock_fd;     /* holds the lock on what path names */
  int live;        /* visible at path: every write is flushed */
  int failed;      /* a write failed: nothing more is written */
  int skip_first;  /* continued file: its last record is the sim's state */
  long records;
  long last_step;  /* of the last record, -1 if none */
  long final_step; /* written at close */
  double *times;   /* of every record, for the XDMF file */
  size_t times_cap;
  size_t nrods;
  hid_t time, step;
  hid_t energy[NCOMP];
  rod_out *rods;
  rl_energy *per_rod; /* scratch for rl_sim_energy */
  rl_units units;     /* of the labels */
  rl_sim_stats stats; /* the sim's, written at close (rl_h5_sink) */
  unsigned more;      /* meta->record */
  hid_t power[3];     /* /power, with RL_H5_FORCES */
  size_t nclamps;     /* /reactions: when the sim has clamps */
  hid_t react[NREACT];
  int has_work;       /* /work: when it has loads, clamps or contact */
  hid_t work[NWORK];
};

/* ---------- attributes ---------- */

/* Creates or replaces the attribute name of obj. */
static int attr_write(hid_t obj, const char *name, hid_t type, hid_t space,
                      const void *buf) {
  if (H5Aexists(obj, name) > 0 && H5Adelete(obj, name) < 0) return -1;
  hid_t a = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  if (a < 0) return -1;
  herr_t rc = H5Awrite(a, type, buf);
  H5Aclose(a);
  return rc < 0 ? -1 : 0;
}

/* An array attribute of the given shape (rank 0: a scalar). */
static int attr_array(hid_t obj, const char *name, hid_t type, int rank, const hsize_t *dims,
                      const void *v) {
  hid_t space = rank ? H5Screate_simple(rank, dims, NULL) : H5Screate(H5S_SCALAR);
  if (space < 0) return -1;
  int rc = attr_write(obj, name, type, space, v);
  H5Sclose(space);
  return rc;
}

static int attr_doubles(hid_t obj, const char *name, const double *v, hsize_t len) {
  return attr_array(obj, name, H5T_NATIVE_DOUBLE, len != 1, &len, v);
}

static int attr_double(hid_t obj, const char *name, double v) {
  return attr_doubles(obj, name, &v, 1);
}

static int attr_long(hid_t obj, const char *name, long long v) {
  return attr_array(obj, name, H5T_NATIVE_LLONG, 0, NULL, &v);
}

/* A variable-length UTF-8 string: h5py reads it as str (a fixed-length one
   would come back as bytes). */
static int attr_string(hid_t obj, const char *name, const char *s) {
  if (!s) s = "";
  hid_t type = H5Tcopy(H5T_C_S1);
  if (type < 0) return -1;
  int rc = -1;
  hid_t space = H5Screate(H5S_SCALAR);
  if (space >= 0 && H5Tset_size(type, H5T_VARIABLE) >= 0 &&
      H5Tset_cset(type, H5T_CSET_UTF8) >= 0)
    rc = attr_write(obj, name, type, space, &s);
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
static int attr_update(hid_t obj, const char *name, hid_t type, const void *buf) {
  if (H5Aexists(obj, name) > 0) {
    hid_t a = H5Aopen(obj, name, H5P_DEFAULT), ft = a >= 0 ? H5Aget_type(a) : -1;
    int same = ft >= 0 && H5Tequal(ft, type) > 0;
    herr_t rc = same ? H5Awrite(a, type, buf) : -1;
    if (ft >= 0) H5Tclose(ft);
    if (a >= 0) H5Aclose(a);
    if (same) return rc < 0 ? -1 : 0;
  }
  return attr_array(obj, name, type, 0, NULL, buf);
}

/* A why-the-run-ended string (at most REASON_SIZE bytes, cut), in place. */
static int attr_reason(hid_t obj, const char *name, const char *s) {
  char buf[REASON_SIZE];
  memset(buf, 0, sizeof buf);
  strncpy(buf, s ? s : "", sizeof buf);
  hid_t type = fixed_string_type();
  int rc = type >= 0 ? attr_update(obj, name, type, buf) : -1;
  if (type >= 0) H5Tclose(type);
  return rc;
}

static int attr_count(hid_t obj, const char *name, long long v) {
  return attr_update(obj, name, H5T_NATIVE_LLONG, &v);
}

/* The attributes a run's end rewrites, in their final shape: for the file
   (records too) and for its /runs/K group. */
static int end_attrs(hid_t obj, const char *reason, long final_step, long records,
                     const rl_sim_stats *st) {
  const long long v[5] = {st->steps, st->flow_evaluations, st->jacobians,
                          st->linear_iterations, st->rejected};
  if (attr_reason(obj, "stop_reason", reason) < 0 || attr_count(obj, "final_step", final_step) < 0 ||
      (records >= 0 && attr_count(obj, "records", records) < 0))
    return -1;
  for (int i = 0; i < 5; i++)
    if (attr_count(obj, stats_names[i], v[i]) < 0) return -1;
  return 0;
}

/* A numeric attribute of len values as doubles; -1 if missing or another size. */
static int attr_read(hid_t obj, const char *name, double *v, hssize_t len) {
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

static void now_utc(char buf[32]) {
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

static int set_compact(hid_t plist) {
  return H5Pset_link_phase_change(plist, COMPACT_MAX, COMPACT_MAX - 1) < 0 ||
         H5Pset_attr_phase_change(plist, COMPACT_MAX, COMPACT_MAX - 1) < 0 ? -1 : 0;
}

static hid_t group_create(hid_t loc, const char *name) {
  hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE), g = -1;
  if (gcpl >= 0 && set_compact(gcpl) == 0)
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
static hid_t series_create(hid_t loc, const char *name, hid_t type, int rank,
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
  if (d >= 0 && attr_string(d, "units", units) < 0) {
    H5Dclose(d);
    d = -1;
  }
  return d;
}

/* The length of the record axis, or -1. */
static long series_len(hid_t d) {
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
  } else if (at + nrows > dims[0]) {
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
static int series_write(hid_t d, hid_t memtype, hsize_t at, hsize_t nrows, const void *buf) {
  if (nrows == 0) return 0;
  hid_t mspace, fspace = series_slab(d, at, nrows, 1, &mspace);
  if (fspace < 0) return -1;
  herr_t rc = H5Dwrite(d, memtype, mspace, fspace, H5P_DEFAULT, buf);
  H5Sclose(mspace);
  H5Sclose(fspace);
  return rc < 0 ? -1 : 0;
}

static int series_read(hid_t d, hid_t memtype, hsize_t at, hsize_t nrows, void *buf) {
  if (nrows == 0) return 0;
  hid_t mspace, fspace = series_slab(d, at, nrows, 0, &mspace);
  if (fspace < 0) return -1;
  herr_t rc = H5Dread(d, memtype, mspace, fspace, H5P_DEFAULT, buf);
  H5Sclose(mspace);
  H5Sclose(fspace);
  return rc < 0 ? -1 : 0;
}

/* Cut the record axis back to len (what a killed or failed write added). */
static int series_truncate(hid_t d, hsize_t len) {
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
static int energy_create(hid_t loc, hid_t ids[NCOMP], rl_units u) {
  hid_t g = group_create(loc, "energy");
  if (g < 0) return -1;
  int rc = 0;
  for (int c = 0; c < NCOMP && rc == 0; c++) {
    ids[c] = series_create(g, energy_names[c], H5T_IEEE_F64LE, 1, NULL,
                           rl_units_label(u, RL_Q_ENERGY), RECORD_ROWS);
    if (ids[c] < 0) rc = -1;
  }
  H5Gclose(g);
  return rc;
}

static int energy_open(hid_t loc, const char *group, hid_t ids[NCOMP]) {
  char name[64];
  for (int c = 0; c < NCOMP; c++) {
    snprintf(name, sizeof name, "%s/%s", group, energy_names[c]);
    if ((ids[c] = H5Dopen2(loc, name, H5P_DEFAULT)) < 0) return -1;
  }
  return 0;
}

static int energy_append(hid_t ids[NCOMP], hsize_t rec, const rl_energy *e) {
  const double v[NCOMP] = {e->bend, e->twist, e->shear, e->stretch, e->tether, e->total};
  for (int c = 0; c < NCOMP; c++)
    if (series_write(ids[c], H5T_NATIVE_DOUBLE, rec, 1, &v[c]) < 0) return -1;
  return 0;
}

/* ---------- the lock ---------- */

/* A writer locks byte 0 of the file, and byte PID_AT + its pid, which another
   process finds with F_OFD_GETLK: an open file description lock has no pid. */
#define PID_AT ((off_t)1 << 40)

static int lock_byte(int fd, off_t at) {
  struct flock fl;
  memset(&fl, 0, sizeof fl);
  fl.l_type = F_WRLCK;
  fl.l_whence = SEEK_SET;
  fl.l_start = at;
  fl.l_len = 1;
  return fcntl(fd, F_OFD_SETLK, &fl);
}

/*
** Lock the file path names (creating it if create): 0 and the descriptor
** that holds the lock in *fd; 1 if another process holds it (*holder: its
** pid, 0 if unknown); -1 with errno.
*/
static int lock_path(const char *path, int create, int *fd, long *holder) {
  for (;;) {
    int d = open(path, O_RDWR | O_CLOEXEC | (create ? O_CREAT : 0), 0666);
    if (d < 0) return -1;
    if (lock_byte(d, 0) < 0) {
      int e = errno;
      if (e == EAGAIN || e == EACCES) {
        struct flock q;
        memset(&q, 0, sizeof q);
        q.l_type = F_WRLCK;
        q.l_whence = SEEK_SET;
        q.l_start = PID_AT; /* l_len 0: to the end, and beyond */
        *holder = fcntl(d, F_OFD_GETLK, &q) == 0 && q.l_type != F_UNLCK
                      ? (long)(q.l_start - PID_AT) : 0;
        close(d);
        return 1;
      }
      close(d);
      errno = e;
      return -1;
    }
    lock_byte(d, PID_AT + getpid()); /* only names the holder */
    struct stat a, b;
    if (fstat(d, &a) == 0 && stat(path, &b) == 0 && a.st_dev == b.st_dev &&
        a.st_ino == b.st_ino) {
      *fd = d;
      return 0;
    }
    close(d); /* renamed or removed before we had it: lock what path names now */
  }
}

static int refuse_held(rl_err *err, const char *path, const char *what, long holder) {
  if (holder > 0)
    return rl_err_set(err, RL_EIO, "output file '%s' is being %s by another run (pid %ld); "
                      "it is left alone", path, what, holder);
  return rl_err_set(err, RL_EIO, "output file '%s' is being %s by another run; it is left "
                    "alone", path, what);
}

/* ---------- parameters and their log ---------- */

static void params_free(rod_params *p) {
  free(p->tethers);
  p->tethers = NULL;
  p->ntethers = 0;
}

static int params_of(const rl_rod *rod, rod_params *p) {
  p->mod = rl_rod_moduli(rod);
  p->kind = (int)rl_rod_omega_kind(rod);
  for (int c = 0; c < 3; c++) p->omega[c] = NAN;
  for (int c = 0; c < 4; c++) p->wave[c] = NAN;
  if (p->kind == RL_OMEGA_CONST) memcpy(p->omega, rl_rod_omega_const(rod), sizeof p->omega);
  if (p->kind == RL_OMEGA_WAVE) {
    const rl_wave *w = rl_rod_wave(rod);
    p->wave[0] = w->kappa1;
    p->wave[1] = w->kappa2;
    p->wave[2] = w->tau;
    p->wave[3] = w->sigma;
  }
  p->ntethers = rl_rod_ntethers(rod);
  p->tethers = malloc((p->ntethers ? p->ntethers : 1) * sizeof *p->tethers);
  if (!p->tethers) return -1;
  for (size_t k = 0; k < p->ntethers; k++) p->tethers[k] = *rl_rod_tether(rod, k);
  return 0;
}

/* Bit for bit (NaN marks what does not apply); a Lua Omega by its kind only. */
static int params_equal(const rod_params *a, const rod_params *b) {
  if (memcmp(&a->mod, &b->mod, sizeof a->mod) || a->kind != b->kind ||
      memcmp(a->omega, b->omega, sizeof a->omega) || memcmp(a->wave, b->wave, sizeof a->wave) ||
      a->ntethers != b->ntethers)
    return 0;
  for (size_t k = 0; k < a->ntethers; k++) {
    const rl_tether *s = &a->tethers[k], *t = &b->tethers[k];
    if (s->node != t->node || memcmp(&s->stiffness, &t->stiffness, sizeof s->stiffness) ||
        memcmp(s->anchor, t->anchor, sizeof s->anchor))
      return 0;
  }
  return 1;
}

static int flush(rl_h5 *h) {
  return h->live && H5Fflush(h->file, H5F_SCOPE_GLOBAL) < 0 ? -1 : 0;
}

/* One row of /rodK/changes: the parameters p in force from `step` on. */
static int changes_write(rl_h5 *h, rod_out *r, const rod_params *p, long long step) {
  const hsize_t at = (hsize_t)r->changes, k = p->ntethers, t0 = (hsize_t)r->tether_rows;
  const double mod[6] = {p->mod.a[0], p->mod.a[1], p->mod.a[2],
                         p->mod.b[0], p->mod.b[1], p->mod.b[2]};
  const long long kind = p->kind, nt = (long long)k;
  long long *node = malloc((k ? k : 1) * sizeof *node);
  double *buf = malloc((k ? 4 * k : 1) * sizeof *buf);
  int rc = -1;
  if (node && buf) {
    double *stiff = buf, *anchor = buf + k;
    for (size_t i = 0; i < k; i++) {
      node[i] = (long long)p->tethers[i].node + 1; /* 1-based, as in Lua */
      stiff[i] = p->tethers[i].stiffness;
      memcpy(anchor + 3 * i, p->tethers[i].anchor, 3 * sizeof(double));
    }
    if (series_write(r->ch[CH_MODULI], H5T_NATIVE_DOUBLE, at, 1, mod) == 0 &&
        series_write(r->ch[CH_KIND], H5T_NATIVE_LLONG, at, 1, &kind) == 0 &&
        series_write(r->ch[CH_OMEGA], H5T_NATIVE_DOUBLE, at, 1, p->omega) == 0 &&
        series_write(r->ch[CH_WAVE], H5T_NATIVE_DOUBLE, at, 1, p->wave) == 0 &&
        series_write(r->ch[CH_NTETHERS], H5T_NATIVE_LLONG, at, 1, &nt) == 0 &&
        series_write(r->ch[CH_NODE], H5T_NATIVE_LLONG, t0, k, node) == 0 &&
        series_write(r->ch[CH_STIFFNESS], H5T_NATIVE_DOUBLE, t0, k, stiff) == 0 &&
        series_write(r->ch[CH_ANCHOR], H5T_NATIVE_DOUBLE, t0, k, anchor) == 0 &&
        flush(h) == 0 &&
        series_write(r->ch[CH_STEP], H5T_NATIVE_LLONG, at, 1, &step) == 0 && flush(h) == 0)
      rc = 0;
  }
  free(node);
  free(buf);
  if (rc == 0) {
    r->changes++;
    r->tether_rows += (long)k;
  }
  return rc;
}

static const struct {
  const char *name, *units, *columns;
  int rank;
  hsize_t row;
  int integer;
} change_sets[NCH] = {
  {"step", "1", "the step count from which the row's parameters are in force", 1, 0, 1},
  {"moduli", "a1-a3 in the rod's a_units, b1-b3 in its b_units", "a1, a2, a3, b1, b2, b3",
   2, 6, 0},
  {"omega_kind", "1", "0 const, 1 helical-wave, 2 lua-function", 1, 0, 1},
  {"omega", "um^-1", "Omega1, Omega2, Omega3 of a const Omega, else NaN", 2, 3, 0},
  {"wave", "as the rod's kappa_units, tau_units, sigma_units",
   "kappa1, kappa2, tau, sigma of a helical-wave Omega, else NaN", 2, 4, 0},
  {"ntethers", "1", "tethers in force: the next ntethers rows of the tether_* datasets", 1, 0,
   1},
  {"tether_node", "1", "node of each tether, numbered from 1", 1, 0, 1},
  {"tether_stiffness", "as the rod's tether_stiffness_units", "stiffness S of each tether",
   1, 0, 0},
  {"tether_anchor", "um", "x, y, z of the anchor P of each tether", 2, 3, 0},
};

static int changes_create(hid_t rod_group, rod_out *r) {
  hid_t g = group_create(rod_group, "changes");
  if (g < 0) return -1;
  int rc = attr_string(g, "contents", "the rod's parameters from each step on at which they "
                       "changed; row 0 holds those at the start of the file's first run");
  for (int c = 0; c < NCH && rc == 0; c++) {
    r->ch[c] = series_create(g, change_sets[c].name,
                             change_sets[c].integer ? H5T_STD_I64LE : H5T_IEEE_F64LE,
                             change_sets[c].rank, &change_sets[c].row, change_sets[c].units,
                             CHANGE_ROWS);
    if (r->ch[c] < 0 || attr_string(r->ch[c], "columns", change_sets[c].columns) < 0) rc = -1;
  }
  H5Gclose(g);
  return rc;
}

/* Read row `row` of a rod's log into p (tether rows from t0). */
static int changes_read(const hid_t ch[NCH], long row, long t0, rod_params *p) {
  double mod[6];
  long long kind, nt;
  if (series_read(ch[CH_MODULI], H5T_NATIVE_DOUBLE, row, 1, mod) < 0 ||
      series_read(ch[CH_KIND], H5T_NATIVE_LLONG, row, 1, &kind) < 0 ||
      series_read(ch[CH_OMEGA], H5T_NATIVE_DOUBLE, row, 1, p->omega) < 0 ||
      series_read(ch[CH_WAVE], H5T_NATIVE_DOUBLE, row, 1, p->wave) < 0 ||
      series_read(ch[CH_NTETHERS], H5T_NATIVE_LLONG, row, 1, &nt) < 0 || kind < 0 ||
      kind > 2 || nt < 0 || nt > (long long)RL_ROD_NMAX)
    return -1;
  for (int c = 0; c < 3; c++) {
    p->mod.a[c] = mod[c];
    p->mod.b[c] = mod[3 + c];
  }
  p->kind = (int)kind;
  p->ntethers = (size_t)nt;
  p->tethers = malloc((p->ntethers ? p->ntethers : 1) * sizeof *p->tethers);
  long long *node = malloc((p->ntethers ? p->ntethers : 1) * sizeof *node);
  double *buf = malloc((p->ntethers ? 4 * p->ntethers : 1) * sizeof *buf);
  int rc = -1;
  if (p->tethers && node && buf &&
      series_read(ch[CH_NODE], H5T_NATIVE_LLONG, t0, p->ntethers, node) == 0 &&
      series_read(ch[CH_STIFFNESS], H5T_NATIVE_DOUBLE, t0, p->ntethers, buf) == 0 &&
      series_read(ch[CH_ANCHOR], H5T_NATIVE_DOUBLE, t0, p->ntethers, buf + p->ntethers) == 0) {
    rc = 0;
    for (size_t k = 0; k < p->ntethers; k++) {
      if (node[k] < 1) rc = -1;
      p->tethers[k].node = (size_t)(node[k] - 1);
      p->tethers[k].stiffness = buf[k];
      memcpy(p->tethers[k].anchor, buf + p->ntethers + 3 * k, 3 * sizeof(double));
    }
  }
  free(node);
  free(buf);
  if (rc) params_free(p);
  return rc;
}

/*
** The log of the rod group g: its committed rows in *rows, the tether rows
** before row `upto` in *t0 (upto = -1: the last row with step <= step,
** returned in *row). -1 if the log is missing or broken.
*/
static int changes_scan(const hid_t ch[NCH], long long step, long *rows, long *row, long *t0) {
  long n = series_len(ch[CH_STEP]);
  if (n < 1) return -1;
  long long *steps = malloc((size_t)n * sizeof *steps), *nt = malloc((size_t)n * sizeof *nt);
  int rc = -1;
  if (steps && nt && series_read(ch[CH_STEP], H5T_NATIVE_LLONG, 0, (hsize_t)n, steps) == 0 &&
      series_read(ch[CH_NTETHERS], H5T_NATIVE_LLONG, 0, (hsize_t)n, nt) == 0) {
    long at = 0, before = 0, sum = 0;
    for (long c = 0; c < n; c++) {
      if (c == 0 || steps[c] <= step) {
        at = c;
        before = sum;
      }
      sum += (long)nt[c];
    }
    *rows = n;
    *row = at;
    *t0 = before;
    rc = 0;
  }
  free(steps);
  free(nt);
  return rc;
}

static int changes_open(hid_t rod_group, hid_t ch[NCH]) {
  char name[64];
  for (int c = 0; c < NCH; c++) {
    snprintf(name, sizeof name, "changes/%s", change_sets[c].name);
    if ((ch[c] = H5Dopen2(rod_group, name, H5P_DEFAULT)) < 0) return -1;
  }
  return 0;
}

int rl_h5_note_changes(rl_h5 *h, rl_sim *sim, rl_err *err) {
  if (h->failed) return 0;
  for (size_t i = 0; i < h->nrods && i < rl_sim_nrods(sim); i++) {
    rl_rod *rod = rl_sim_rod(sim, i);
    rod_out *r = &h->rods[i];
    if (rl_rod_version(rod) == r->version) continue;
    r->version = rl_rod_version(rod);
    rod_params now;
    if (params_of(rod, &now) < 0)
      return rl_err_set(err, RL_ENOMEM, "no memory to compare the parameters of rod %zu",
                        i + 1), -1;
    if (params_equal(&now, &r->last)) {
      params_free(&now);
      continue;
    }
    if (changes_write(h, r, &now, rl_sim_steps(sim)) < 0) {
      params_free(&now);
      h->failed = 1;
      return rl_h5_fail(err, NULL, "cannot log the new parameters of rod %zu in '%s'", i + 1,
                        h->path);
    }
    params_free(&r->last);
    r->last = now;
  }
  return 0;
}

/* ---------- what ran ---------- */

static int write_sim_attrs(hid_t file, rl_sim *sim, const rl_h5_meta *meta) {
  rl_sim_params p = rl_sim_params_get(sim);
  rl_units u = rl_sim_units(sim);
  char created[32];
  now_utc(created);
  if (p.method == RL_BDF &&
      (attr_double(file, "rtol", p.rtol) < 0 || attr_double(file, "atol", p.atol) < 0 ||
       attr_double(file, "dt_max", p.dt_max) < 0 || attr_double(file, "dt_init", p.dt_init) < 0 ||
       attr_long(file, "max_order", p.max_order) < 0))
    return -1;
  return attr_double(file, "mu", p.mu) < 0 || attr_double(file, "eps", p.eps) < 0 ||
         attr_double(file, "dt", p.dt) < 0 ||
         attr_long(file, "nrods", (long long)rl_sim_nrods(sim)) < 0 ||
         attr_string(file, "method", rl_method_name(p.method)) < 0 ||
         attr_string(file, "units", rl_units_name(u)) < 0 ||
         attr_string(file, "units_description", rl_units_description(u)) < 0 ||
         attr_string(file, "torque", rl_sim_torque(sim) == RL_TORQUE_VARIATIONAL
                                         ? "variational" : "thesis") < 0 ||
         attr_string(file, "mu_units", rl_units_label(u, RL_Q_VISCOSITY)) < 0 ||
         attr_string(file, "eps_units", "um") < 0 ||
         attr_string(file, "dt_units", "s") < 0 ||
         attr_string(file, "rodlab_version", RL_VERSION) < 0 ||
         attr_string(file, "git_rev", RL_GIT_REV) < 0 ||
         attr_string(file, "created", created) < 0 ||
         end_attrs(file, "running", rl_sim_steps(sim), 0, &(rl_sim_stats){0}) < 0 ||
         attr_string(file, "scenario_path", meta->scenario_path) < 0 ||
         attr_string(file, "scenario_source", meta->scenario_source) < 0 ||
         attr_string(file, "command_line", meta->command_line) < 0 ? -1 : 0;
}

/* The script's parameters, one attribute each, typed; a name given twice:
   the last value holds. */
static int write_params(hid_t g, const rl_h5_meta *meta) {
  for (size_t i = 0; i < meta->nparams; i++) {
    const rl_h5_param *p = &meta->params[i];
    int rc;
    switch (p->type) {
    case RL_PARAM_NUMBER: rc = attr_double(g, p->name, p->number); break;
    case RL_PARAM_INTEGER: rc = attr_long(g, p->name, p->integer); break;
    case RL_PARAM_BOOLEAN: rc = attr_string(g, p->name, p->integer ? "true" : "false"); break;
    default: rc = attr_string(g, p->name, p->string); break;
    }
    if (rc < 0) return -1;
  }
  return 0;
}

/* The run's settings (meta->run), as sim:run got them. */
static int write_settings(hid_t g, const rl_h5_meta *meta) {
  const rl_run_opts *o = meta->run;
  if (!o) return 0;
  const char *stop = o->stop ? "function" : o->energy_stop ? "energy_below" : "none";
  return (o->steps >= 0 && attr_long(g, "steps", o->steps) < 0) ||
         (!isnan(o->t_end) && attr_double(g, "t_end", o->t_end) < 0) ||
         attr_string(g, "stop", stop) < 0 ||
         (o->energy_stop && attr_double(g, "energy_below", o->energy_below) < 0) ||
         (o->stop && attr_string(g, "stop_function", meta->stop_label) < 0) ||
         attr_long(g, "check_every", o->check_every) < 0 ||
         attr_long(g, "every", o->every) < 0 ? -1 : 0;
}

/* /runs/K for the run that opens the file now, and its /runs/K/params. */
static int write_run(rl_h5 *h, long k, rl_sim *sim, const rl_h5_meta *meta,
                     rl_h5_mode mode) {
  char name[32], created[32];
  now_utc(created);
  snprintf(name, sizeof name, "runs/%ld", k);
  h->run = group_create(h->file, name);
  if (h->run < 0) return -1;
  hid_t g = group_create(h->run, "params");
  if (g < 0) return -1;
  int rc = write_params(g, meta);
  H5Gclose(g);
  return rc < 0 || attr_string(h->run, "mode", mode_names[mode]) < 0 ||
         attr_long(h->run, "start_step", rl_sim_steps(sim)) < 0 ||
         attr_double(h->run, "start_time", rl_sim_time(sim)) < 0 ||
         attr_long(h->run, "first_record", h->skip_first ? h->records : h->records + 1) < 0 ||
         attr_string(h->run, "created", created) < 0 ||
         attr_string(h->run, "rodlab_version", RL_VERSION) < 0 ||
         attr_string(h->run, "git_rev", RL_GIT_REV) < 0 ||
         attr_string(h->run, "command_line", meta->command_line) < 0 ||
         attr_string(h->run, "scenario_path", meta->scenario_path) < 0 ||
         attr_string(h->run, "scenario_source", meta->scenario_source) < 0 ||
         end_attrs(h->run, "running", rl_sim_steps(sim), -1, &(rl_sim_stats){0}) < 0 ||
         write_settings(h->run, meta) < 0 ? -1 : 0;
}

static int write_rod_attrs(hid_t g, const rl_rod *rod, rl_units u) {
  rl_moduli mod = rl_rod_moduli(rod);
  static const char *const a_names[3] = {"a1", "a2", "a3"};
  static const char *const b_names[3] = {"b1", "b2", "b3"};
  if (attr_long(g, "n", (long long)rl_rod_n(rod)) < 0 ||
      attr_double(g, "ds", rl_rod_ds(rod)) < 0 ||
      attr_string(g, "ds_units", "um") < 0 ||
      attr_string(g, "a_units", rl_units_label(u, RL_Q_BENDING_MODULUS)) < 0 ||
      attr_string(g, "b_units", rl_units_label(u, RL_Q_FORCE)) < 0)
    return -1;
  for (int i = 0; i < 3; i++)
    if (attr_double(g, a_names[i], mod.a[i]) < 0 ||
        attr_double(g, b_names[i], mod.b[i]) < 0)
      return -1;
  switch (rl_rod_omega_kind(rod)) {
  case RL_OMEGA_CONST:
    if (attr_string(g, "omega_kind", "const") < 0 ||
        attr_doubles(g, "omega", rl_rod_omega_const(rod), 3) < 0 ||
        attr_string(g, "omega_units", "um^-1") < 0)
      return -1;
    break;
  case RL_OMEGA_WAVE: {
    const rl_wave *w = rl_rod_wave(rod);
    if (attr_string(g, "omega_kind", "helical-wave") < 0 ||
        attr_double(g, "kappa1", w->kappa1) < 0 ||
        attr_double(g, "kappa2", w->kappa2) < 0 ||
        attr_double(g, "tau", w->tau) < 0 || attr_double(g, "sigma", w->sigma) < 0 ||
        attr_string(g, "kappa_units", "um^-1") < 0 ||
        attr_string(g, "tau_units", "um^-1") < 0 ||
        attr_string(g, "sigma_units", "um s^-1") < 0)
      return -1;
    break;
  }
  case RL_OMEGA_FN:
    if (attr_string(g, "omega_kind", "lua-function") < 0) return -1;
    break;
  }
  size_t nt = rl_rod_ntethers(rod);
  if (attr_long(g, "ntethers", (long long)nt) < 0) return -1;
  if (nt == 0) return 0;
  long long *node = malloc(nt * sizeof *node);
  double *buf = malloc(4 * nt * sizeof *buf);
  int rc = -1;
  if (node && buf) {
    double *stiff = buf, *anchor = buf + nt;
    for (size_t k = 0; k < nt; k++) {
      const rl_tether *t = rl_rod_tether(rod, k);
      node[k] = (long long)t->node + 1; /* 1-based, as in Lua */
      stiff[k] = t->stiffness;
      memcpy(anchor + 3 * k, t->anchor, sizeof t->anchor);
    }
    const hsize_t dims[2] = {nt, 3}; /* (k,) and (k, 3) whatever k */
    rc = attr_array(g, "tether_node", H5T_NATIVE_LLONG, 1, dims, node) < 0 ||
         attr_array(g, "tether_stiffness", H5T_NATIVE_DOUBLE, 1, dims, stiff) < 0 ||
         attr_array(g, "tether_anchor", H5T_NATIVE_DOUBLE, 2, dims, anchor) < 0 ||
         attr_string(g, "tether_stiffness_units", rl_units_label(u, RL_Q_STIFFNESS)) < 0 ||
         attr_string(g, "tether_anchor_units", "um") < 0 ? -1 : 0;
  }
  free(node);
  free(buf);
  return rc;
}

/* ---------- the handle ---------- */

static void close_ids(rl_h5 *h) {
  H5E_BEGIN_TRY {
    H5Dclose(h->time);
    H5Dclose(h->step);
    H5Gclose(h->run);
    for (int c = 0; c < NCOMP; c++) H5Dclose(h->energy[c]);
    for (size_t i = 0; h->rods && i < h->nrods; i++) {
      rod_out *r = &h->rods[i];
      H5Dclose(r->positions);
      H5Dclose(r->frames);
      H5Dclose(r->velocities);
      H5Dclose(r->segment_energy);
      for (int c = 0; c < NCOMP; c++) H5Dclose(r->energy[c]);
      for (int c = 0; c < NMORE; c++) H5Dclose(r->more[c]);
      for (int c = 0; c < NCH; c++) H5Dclose(r->ch[c]);
    }
    for (int c = 0; c < 3; c++) H5Dclose(h->power[c]);
    for (int c = 0; c < NREACT; c++) H5Dclose(h->react[c]);
    for (int c = 0; c < NWORK; c++) H5Dclose(h->work[c]);
  } H5E_END_TRY;
}

/* Frees h; the datasets and the file must already be closed or invalid. */
static void free_h5(rl_h5 *h) {
  for (size_t i = 0; h->rods && i < h->nrods; i++) {
    free(h->rods[i].eseg);
    params_free(&h->rods[i].last);
  }
  if (h->lock_fd >= 0) close(h->lock_fd);
  free(h->rods);
  free(h->per_rod);
  free(h->times);
  free(h->part);
  free(h->path);
  free(h);
}

/* A failed open: close what is open, remove the unfinished path.part. */
static void abandon(rl_h5 *h) {
  close_ids(h);
  H5E_BEGIN_TRY {
    H5Fclose(h->file);
  } H5E_END_TRY;
  if (h->part) unlink(h->part);
  free_h5(h);
}

static char *with_suffix(const char *path, size_t keep, const char *suffix) {
  char *s = malloc(keep + strlen(suffix) + 1);
  if (s) {
    memcpy(s, path, keep);
    strcpy(s + keep, suffix);
  }
  return s;
}

/* path with a trailing .h5 replaced by .xdmf, else .xdmf appended. */
static char *xdmf_path(const char *path) {
  size_t len = strlen(path);
  if (len >= 3 && strcmp(path + len - 3, ".h5") == 0) len -= 3;
  return with_suffix(path, len, ".xdmf");
}

static rl_h5 *h5_new(const char *path, rl_sim *sim, unsigned record, rl_err *err) {
  rl_h5 *h = calloc(1, sizeof *h);
  if (h) {
    h->lock_fd = -1;
    h->last_step = -1;
    h->nrods = rl_sim_nrods(sim);
    h->rods = calloc(h->nrods, sizeof *h->rods);
    h->per_rod = calloc(h->nrods, sizeof *h->per_rod);
    h->path = with_suffix(path, strlen(path), "");
  }
  if (!h || !h->rods || !h->per_rod || !h->path) {
    if (h) free_h5(h);
    rl_err_set(err, RL_ENOMEM, "no memory for output file '%s'", path);
    return NULL;
  }
  /* ids start invalid, so that a partial setup closes in one place */
  h->file = h->run = h->time = h->step = -1;
  for (int c = 0; c < NCOMP; c++) h->energy[c] = -1;
  for (int c = 0; c < 3; c++) h->power[c] = -1;
  for (int c = 0; c < NREACT; c++) h->react[c] = -1;
  for (int c = 0; c < NWORK; c++) h->work[c] = -1;
  h->units = rl_sim_units(sim);
  h->more = record;
  h->nclamps = rl_sim_nclamps(sim);
  h->has_work = rl_sim_has_outside(sim);
  for (size_t i = 0; i < h->nrods; i++) {
    rod_out *r = &h->rods[i];
    r->positions = r->frames = r->velocities = r->segment_energy = -1;
    for (int c = 0; c < NCOMP; c++) r->energy[c] = -1;
    for (int c = 0; c < NCH; c++) r->ch[c] = -1;
    for (int c = 0; c < NMORE; c++) r->more[c] = -1;
    r->n = rl_rod_n(rl_sim_rod(sim, i));
    r->eseg = malloc(4 * (r->n - 1) * sizeof *r->eseg);
    if (!r->eseg) {
      free_h5(h);
      rl_err_set(err, RL_ENOMEM, "no memory for output file '%s'", path);
      return NULL;
    }
  }
  return h;
}

/* The 1.10 format (SWMR needs it), without HDF5's file locks (ours rule). */
static hid_t writer_fapl(int clear_flags) {
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (fapl < 0) return -1;
  if (H5Pset_libver_bounds(fapl, H5F_LIBVER_V110, H5F_LIBVER_V110) < 0 ||
      H5Pset_file_locking(fapl, 0, 1) < 0 || H5Pset_alignment(fapl, 0, 4096) < 0) {
    H5Pclose(fapl);
    return -1;
  }
  if (clear_flags) {
    /* h5clear's property: a writer that died left the file marked as open
       for SWMR writing; we hold the lock, so no writer is left */
    hbool_t clear = 1;
    H5E_BEGIN_TRY {
      H5Pset(fapl, "clear_status_flags", &clear);
    } H5E_END_TRY;
  }
  return fapl;
}

static int create_rod(rl_h5 *h, size_t i, const rl_rod *rod, long long step) {
  rod_out *r = &h->rods[i];
  char name[32];
  snprintf(name, sizeof name, "rod%zu", i + 1);
  hid_t g = group_create(h->file, name);
  if (g < 0) return -1;
  const hsize_t vec[2] = {r->n, 3}, mat[3] = {r->n, 3, 3}, seg[2] = {r->n - 1, 4};
  int rc = -1;
  if (write_rod_attrs(g, rod, h->units) == 0 &&
      (r->positions = series_create(g, "positions", H5T_IEEE_F64LE, 3, vec, "um", RECORD_ROWS)) >= 0 &&
      attr_string(r->positions, "columns", "x, y, z") == 0 &&
      (r->frames = series_create(g, "frames", H5T_IEEE_F64LE, 4, mat, "1", RECORD_ROWS)) >= 0 &&
      attr_string(r->frames, "layout", "frames[r][k][i][j]: component j (x, y, z) of "
                  "director D(i+1) of node k+1 in record r+1; D3 is the tangent") == 0 &&
      (r->velocities = series_create(g, "velocities", H5T_IEEE_F64LE, 3, vec, "um/s", RECORD_ROWS)) >= 0 &&
      attr_string(r->velocities, "columns", "x, y, z") == 0 &&
      (r->segment_energy =
           series_create(g, "segment_energy", H5T_IEEE_F64LE, 3, seg,
                         rl_units_label(h->units, RL_Q_ENERGY), RECORD_ROWS)) >= 0 &&
      attr_string(r->segment_energy, "columns", "bend, twist, shear, stretch") == 0 &&
      attr_string(r->segment_energy, "rows", "segment k joins nodes k and k+1 (from 1)") == 0 &&
      energy_create(g, r->energy, h->units) == 0 && changes_create(g, r) == 0 &&
      params_of(rod, &r->last) == 0 && changes_write(h, r, &r->last, step) == 0)
    rc = 0;
  for (int c = 0; rc == 0 && c < NMORE; c++) {
    if (!(h->more & (c < 5 ? RL_H5_PARTS : RL_H5_FORCES))) continue;
    r->more[c] = series_create(g, more_names[c], H5T_IEEE_F64LE, 3, vec,
                               rl_units_label(h->units, more_quantities[c]), RECORD_ROWS);
    if (r->more[c] < 0) rc = -1;
  }
  r->version = rl_rod_version(rod);
  H5Gclose(g);
  return rc;
}

/* The attributes of /reactions: each clamp's rod and node (from 1), its motor
   ("none", "rate" or "torque", comma-separated) and axis. */
static int reaction_attrs(hid_t g, rl_sim *sim, size_t K) {
  long long *ids = malloc(2 * K * sizeof *ids);
  double *axis = malloc(3 * K * sizeof *axis);
  char *motors = malloc(8 * K + 1);
  int rc = -1;
  if (ids && axis && motors) {
    motors[0] = 0;
    for (size_t i = 0, k = 0; i < rl_sim_nrods(sim); i++) {
      const rl_loads *l = rl_sim_loads(sim, i);
      for (size_t j = 0; l && j < rl_loads_nclamps(l); j++, k++) {
        const rl_clamp *c = rl_loads_clamp_get(l, j);
        ids[k] = (long long)i + 1;
        ids[K + k] = (long long)c->node + 1;
        memcpy(axis + 3 * k, c->axis, 3 * sizeof *axis);
        strcat(motors, k ? "," : "");
        strcat(motors, c->motor == RL_MOTOR_RATE    ? "rate"
                       : c->motor == RL_MOTOR_TORQUE ? "torque"
                                                     : "none");
      }
    }
    const hsize_t dims[2] = {K, 3};
    rc = attr_array(g, "rod", H5T_NATIVE_LLONG, 1, dims, ids) < 0 ||
         attr_array(g, "node", H5T_NATIVE_LLONG, 1, dims, ids + K) < 0 ||
         attr_array(g, "axis", H5T_NATIVE_DOUBLE, 2, dims, axis) < 0 ||
         attr_string(g, "motor", motors) < 0 ? -1 : 0;
  }
  free(ids);
  free(axis);
  free(motors);
  return rc;
}

/* /reactions, /work and /power, when the sim has what they record (clamps;
   loads, clamps or contact; meta->record's RL_H5_FORCES). */
static int create_outside(rl_h5 *h, rl_sim *sim) {
  const size_t K = h->nclamps;
  const hsize_t vec[2] = {K, 3}, one[1] = {K};
  const rl_quantity rq[NREACT] = {RL_Q_FORCE, RL_Q_TORQUE, RL_Q_TORQUE,
                                  RL_Q_ANGULAR_VELOCITY, RL_Q_POWER};
  int rc = 0;
  if (h->has_work) {
    hid_t g = group_create(h->file, "work");
    for (int c = 0; c < NWORK && g >= 0; c++)
      if ((h->work[c] = series_create(g, work_names[c], H5T_IEEE_F64LE, 1, NULL,
                                      rl_units_label(h->units, work_quantities[c]),
                                      RECORD_ROWS)) < 0)
        rc = -1;
    if (g < 0) return -1;
    H5Gclose(g);
  }
  if (rc == 0 && K > 0) {
    hid_t g = group_create(h->file, "reactions");
    if (g < 0) return -1;
    rc = reaction_attrs(g, sim, K);
    for (int c = 0; rc == 0 && c < NREACT; c++)
      if ((h->react[c] = series_create(g, react_names[c], H5T_IEEE_F64LE, c < 2 ? 3 : 2,
                                       c < 2 ? vec : one, rl_units_label(h->units, rq[c]),
                                       RECORD_ROWS)) < 0)
        rc = -1;
    H5Gclose(g);
  }
  if (rc == 0 && (h->more & RL_H5_FORCES)) {
    hid_t g = group_create(h->file, "power");
    for (int c = 0; c < 3 && g >= 0; c++)
      if ((h->power[c] = series_create(g, power_names[c], H5T_IEEE_F64LE, 1, NULL,
                                       rl_units_label(h->units, RL_Q_POWER), RECORD_ROWS)) < 0)
        rc = -1;
    if (g < 0) return -1;
    H5Gclose(g);
  }
  return rc;
}

/* The same datasets of a file being continued: the sim must ask for what
   the file holds. */
static int open_outside(rl_h5 *h, rl_err *err) {
  char name[64];
  for (int c = 0; h->has_work && c < NWORK; c++) {
    snprintf(name, sizeof name, "work/%s", work_names[c]);
    if ((h->work[c] = H5Dopen2(h->file, name, H5P_DEFAULT)) < 0)
      return rl_h5_fail(err, NULL, "'%s' has no /%s, and the sim has loads, clamps or "
                        "contact", h->path, name);
  }
  for (int c = 0; h->nclamps && c < NREACT; c++) {
    snprintf(name, sizeof name, "reactions/%s", react_names[c]);
    if ((h->react[c] = H5Dopen2(h->file, name, H5P_DEFAULT)) < 0)
      return rl_h5_fail(err, NULL, "'%s' has no /%s, and the sim has clamps", h->path, name);
  }
  for (int c = 0; (h->more & RL_H5_FORCES) && c < 3; c++) {
    snprintf(name, sizeof name, "power/%s", power_names[c]);
    if ((h->power[c] = H5Dopen2(h->file, name, H5P_DEFAULT)) < 0)
      return rl_h5_fail(err, NULL, "'%s' has no /%s: it was not written with record = "
                        "{ \"forces\" }", h->path, name);
  }
  for (size_t i = 0; i < h->nrods; i++)
    for (int c = 0; c < NMORE; c++) {
      if (!(h->more & (c < 5 ? RL_H5_PARTS : RL_H5_FORCES))) continue;
      snprintf(name, sizeof name, "rod%zu/%s", i + 1, more_names[c]);
      if ((h->rods[i].more[c] = H5Dopen2(h->file, name, H5P_DEFAULT)) < 0)
        return rl_h5_fail(err, NULL, "'%s' has no /%s: it was not written with this "
                          "'record'", h->path, name);
    }
  return 0;
}

/* Every dataset beyond the rods' own: the record axis of each back to len. */
static int truncate_outside(rl_h5 *h, hsize_t len) {
  int cut = 0;
  for (int c = 0; c < NWORK; c++) cut |= h->work[c] >= 0 && series_truncate(h->work[c], len) < 0;
  for (int c = 0; c < NREACT; c++)
    cut |= h->react[c] >= 0 && series_truncate(h->react[c], len) < 0;
  for (int c = 0; c < 3; c++) cut |= h->power[c] >= 0 && series_truncate(h->power[c], len) < 0;
  for (size_t i = 0; i < h->nrods; i++)
    for (int c = 0; c < NMORE; c++)
      cut |= h->rods[i].more[c] >= 0 && series_truncate(h->rods[i].more[c], len) < 0;
  return cut ? -1 : 0;
}

/* path.part into place: replacing path, or only if there is none. */
static int publish(const char *from, const char *to, int noreplace) {
  if (noreplace) {
    if (renameat2(AT_FDCWD, from, AT_FDCWD, to, RENAME_NOREPLACE) == 0) return 0;
    if (errno != EINVAL && errno != ENOSYS) return -1;
    if (access(to, F_OK) == 0) { /* no RENAME_NOREPLACE here: the check we can make */
      errno = EEXIST;
      return -1;
    }
  }
  return rename(from, to);
}

static int refuse_existing(rl_err *err, const char *what) {
  return rl_err_set(err, RL_EIO, "output file '%s' exists; remove it or allow overwriting it "
                    "(overwrite = true), or continue it (append = true)", what);
}

/* A new file at h->path (RL_H5_NEW or RL_H5_OVERWRITE). */
static int create_new(rl_h5 *h, rl_h5_mode mode, rl_sim *sim, const rl_h5_meta *meta,
                      rl_err *err) {
  const char *path = h->path;
  char *part = with_suffix(path, strlen(path), ".part"), *xpath = xdmf_path(path);
  int old_fd = -1, rc = -1;
  long holder = 0;
  if (!part || !xpath) {
    rl_err_set(err, RL_ENOMEM, "no memory for output file '%s'", path);
    goto out;
  }
  int lr = lock_path(part, 1, &h->lock_fd, &holder);
  if (lr != 0) {
    if (lr == 1) refuse_held(err, path, "created", holder);
    else rl_err_set(err, RL_EIO, "cannot create output file '%s': %s", part, strerror(errno));
    goto out;
  }
  h->part = part; /* ours now: removed if we fail */
  part = NULL;
  if (access(path, F_OK) == 0) {
    if (mode == RL_H5_NEW) {
      refuse_existing(err, path);
      goto out;
    }
    lr = lock_path(path, 0, &old_fd, &holder);
    if (lr == 1 || (lr < 0 && errno != ENOENT)) {
      if (lr == 1) refuse_held(err, path, "written", holder);
      else rl_err_set(err, RL_EIO, "cannot lock output file '%s': %s", path, strerror(errno));
      goto out;
    }
  }
  if (mode == RL_H5_NEW && access(xpath, F_OK) == 0) {
    rl_err_set(err, RL_EIO, "'%s' exists (the ParaView file of an earlier run); remove it "
               "or allow overwriting it (overwrite = true)", xpath);
    goto out;
  }
  hid_t fapl = writer_fapl(0);
  hid_t fcpl = H5Pcreate(H5P_FILE_CREATE); /* the root group, as group_create's */
  if (fapl >= 0 && fcpl >= 0 && set_compact(fcpl) == 0)
    h->file = H5Fcreate(h->part, H5F_ACC_TRUNC, fcpl, fapl);
  if (fcpl >= 0) H5Pclose(fcpl);
  if (fapl >= 0) H5Pclose(fapl);
  if (h->file < 0) {
    rl_h5_fail(err, NULL, "cannot create output file '%s'", path);
    goto out;
  }
  rl_h5_meta none = {0};
  if (!meta) meta = &none;
  const long long step = rl_sim_steps(sim);
  hid_t runs = -1;
  if (write_sim_attrs(h->file, sim, meta) < 0 ||
      (runs = group_create(h->file, "runs")) < 0 ||
      write_run(h, 1, sim, meta, mode) < 0 ||
      H5Lcreate_hard(h->file, "runs/1/params", h->file, "params", H5P_DEFAULT,
                     H5P_DEFAULT) < 0) {
    if (runs >= 0) H5Gclose(runs);
    rl_h5_fail(err, NULL, "cannot write the parameters to '%s'", path);
    goto out;
  }
  H5Gclose(runs);
  if ((h->time = series_create(h->file, "time", H5T_IEEE_F64LE, 1, NULL, "s", RECORD_ROWS)) < 0 ||
      (h->step = series_create(h->file, "step", H5T_STD_I64LE, 1, NULL, "1", RECORD_ROWS)) < 0 ||
      energy_create(h->file, h->energy, h->units) < 0 || create_outside(h, sim) < 0) {
    rl_h5_fail(err, NULL, "cannot create the datasets of '%s'", path);
    goto out;
  }
  for (size_t i = 0; i < h->nrods; i++)
    if (create_rod(h, i, rl_sim_rod(sim, i), step) < 0) {
      rl_h5_fail(err, NULL, "cannot create group /rod%zu in '%s'", i + 1, path);
      goto out;
    }
  if (H5Fstart_swmr_write(h->file) < 0) {
    rl_h5_fail(err, NULL, "cannot write '%s'", path);
    goto out;
  }
  /* the old sidecar described the file being replaced */
  if (mode != RL_H5_NEW && unlink(xpath) != 0 && errno != ENOENT) {
    rl_err_set(err, RL_EIO, "cannot remove '%s': %s", xpath, strerror(errno));
    goto out;
  }
  if (publish(h->part, path, mode == RL_H5_NEW) != 0) {
    if (errno == EEXIST) refuse_existing(err, path);
    else rl_err_set(err, RL_EIO, "cannot rename '%s' to '%s': %s", h->part, path,
                    strerror(errno));
    goto out;
  }
  free(h->part);
  h->part = NULL;
  h->live = 1;
  rc = 0;
out:
  if (old_fd >= 0) close(old_fd);
  free(part);
  free(xpath);
  return rc;
}

/* Whether the rods of sim are, bit for bit, in the state of record rec. */
static int same_state(rl_h5 *h, rl_sim *sim, long rec, size_t *which) {
  for (size_t i = 0; i < h->nrods; i++) {
    rod_out *r = &h->rods[i];
    rl_rod *rod = rl_sim_rod(sim, i);
    double *x = malloc(12 * r->n * sizeof *x);
    int same = x && series_read(r->positions, H5T_NATIVE_DOUBLE, rec, 1, x) == 0 &&
               series_read(r->frames, H5T_NATIVE_DOUBLE, rec, 1, x + 3 * r->n) == 0 &&
               memcmp(x, rl_rod_positions(rod), 3 * r->n * sizeof *x) == 0 &&
               memcmp(x + 3 * r->n, rl_rod_frames(rod), 9 * r->n * sizeof *x) == 0;
    free(x);
    if (!same) {
      *which = i;
      return 0;
    }
  }
  return 1;
}

static int open_rod(rl_h5 *h, size_t i, rl_sim *sim, rl_err *err) {
  rod_out *r = &h->rods[i];
  char name[32];
  snprintf(name, sizeof name, "rod%zu", i + 1);
  hid_t g = H5Gopen2(h->file, name, H5P_DEFAULT);
  double n = 0;
  if (g < 0 || attr_read(g, "n", &n, 1) < 0 ||
      (r->positions = H5Dopen2(g, "positions", H5P_DEFAULT)) < 0 ||
      (r->frames = H5Dopen2(g, "frames", H5P_DEFAULT)) < 0 ||
      (r->velocities = H5Dopen2(g, "velocities", H5P_DEFAULT)) < 0 ||
      (r->segment_energy = H5Dopen2(g, "segment_energy", H5P_DEFAULT)) < 0 ||
      energy_open(g, "energy", r->energy) < 0 || changes_open(g, r->ch) < 0) {
    if (g >= 0) H5Gclose(g);
    return rl_h5_fail(err, NULL, "'%s' is not a rodlab output file with a /%s", h->path, name);
  }
  H5Gclose(g);
  if (n != (double)r->n)
    return rl_err_set(err, RL_EINVAL, "'%s' holds rod %zu with n = %.0f; the sim's has "
                      "n = %zu", h->path, i + 1, n, r->n), -1;
  long row, t0;
  if (changes_scan(r->ch, LLONG_MAX, &r->changes, &row, &t0) < 0 ||
      changes_read(r->ch, row, t0, &r->last) < 0)
    return rl_h5_fail(err, NULL, "cannot read the parameter log /%s/changes of '%s'", name,
                      h->path);
  r->tether_rows = t0 + (long)r->last.ntethers;
  for (int c = 0; c < NCH; c++)
    if (series_truncate(r->ch[c], c >= CH_NODE ? r->tether_rows : r->changes) < 0)
      return rl_h5_fail(err, NULL, "cannot write '%s'", h->path);
  /* compared at the first record: what changed between the runs */
  r->version = rl_rod_version(rl_sim_rod(sim, i)) - 1;
  return 0;
}

/* Continue the file at h->path, which h->lock_fd holds. */
static int open_existing(rl_h5 *h, rl_sim *sim, const rl_h5_meta *meta, rl_err *err) {
  const char *path = h->path;
  hid_t fapl = writer_fapl(1);
  if (fapl >= 0) h->file = H5Fopen(path, H5F_ACC_RDWR, fapl);
  if (fapl >= 0) H5Pclose(fapl);
  if (h->file < 0) return rl_h5_fail(err, NULL, "cannot open '%s' to continue it", path);
  /* a killed writer can leave the superblock's end of allocation below the
     data it wrote: new objects would be placed over them (h5clear -i) */
  if (H5Fincrement_filesize(h->file, 0) < 0)
    return rl_h5_fail(err, NULL, "cannot open '%s' to continue it", path);
  rl_sim_params p = rl_sim_params_get(sim);
  double fp[4];
  if (attr_read(h->file, "nrods", &fp[0], 1) < 0 || attr_read(h->file, "mu", &fp[1], 1) < 0 ||
      attr_read(h->file, "eps", &fp[2], 1) < 0 || attr_read(h->file, "dt", &fp[3], 1) < 0)
    return rl_err_set(err, RL_EIO, "'%s' is not a rodlab output file", path), -1;
  if (fp[0] != (double)h->nrods || fp[1] != p.mu || fp[2] != p.eps || fp[3] != p.dt)
    return rl_err_set(err, RL_EINVAL, "'%s' was written for %.0f rods, mu = %.17g, eps = "
                      "%.17g, dt = %.17g; the sim has %zu, %.17g, %.17g, %.17g", path, fp[0],
                      fp[1], fp[2], fp[3], h->nrods, p.mu, p.eps, p.dt), -1;
  if ((h->time = H5Dopen2(h->file, "time", H5P_DEFAULT)) < 0 ||
      (h->step = H5Dopen2(h->file, "step", H5P_DEFAULT)) < 0 ||
      energy_open(h->file, "energy", h->energy) < 0)
    return rl_h5_fail(err, NULL, "'%s' is not a rodlab output file", path);
  for (size_t i = 0; i < h->nrods; i++)
    if (open_rod(h, i, sim, err) < 0) return -1;
  if (open_outside(h, err) < 0) return -1;
  long rec = series_len(h->time);
  h->times = malloc((size_t)(rec > 0 ? rec : 1) * sizeof *h->times);
  if (rec < 0 || !h->times || series_read(h->time, H5T_NATIVE_DOUBLE, 0, rec, h->times) < 0)
    return rl_h5_fail(err, NULL, "cannot read /time of '%s'", path);
  h->records = rec;
  h->times_cap = (size_t)(rec > 0 ? rec : 1);
  long long last = -1;
  if (rec > 0 && series_read(h->step, H5T_NATIVE_LLONG, rec - 1, 1, &last) < 0)
    return rl_h5_fail(err, NULL, "cannot read /step of '%s'", path);
  h->last_step = h->final_step = (long)last;
  /* what a killed or failed writer left beyond the last complete record */
  int cut = series_truncate(h->step, rec) < 0;
  for (int c = 0; c < NCOMP; c++) cut |= series_truncate(h->energy[c], rec) < 0;
  for (size_t i = 0; i < h->nrods; i++) {
    rod_out *r = &h->rods[i];
    cut |= series_truncate(r->positions, rec) < 0 || series_truncate(r->frames, rec) < 0 ||
           series_truncate(r->velocities, rec) < 0 ||
           series_truncate(r->segment_energy, rec) < 0;
    for (int c = 0; c < NCOMP; c++) cut |= series_truncate(r->energy[c], rec) < 0;
  }
  cut |= truncate_outside(h, (hsize_t)rec) < 0;
  if (cut) return rl_h5_fail(err, NULL, "cannot write '%s'", path);
  const long steps = rl_sim_steps(sim);
  if (rec > 0 && steps < last)
    return rl_err_set(err, RL_EINVAL, "'%s' ends at step %lld (record %ld); the sim is at "
                      "step %ld: restore it first (sim:restore), or write another file", path,
                      last, rec, steps), -1;
  if (rec > 0 && steps == last) {
    size_t which;
    if (!same_state(h, sim, rec - 1, &which))
      return rl_err_set(err, RL_EINVAL, "rod %zu of the sim is not in the state of the last "
                        "record (%ld, step %lld) of '%s': restore it first "
                        "(sim:restore(path))", which + 1, rec, last, path), -1;
    h->skip_first = 1;
  }
  H5G_info_t runs;
  if (H5Gget_info_by_name(h->file, "runs", &runs, H5P_DEFAULT) < 0)
    return rl_h5_fail(err, NULL, "'%s' has no /runs: not a file rodlab can continue", path);
  rl_h5_meta none = {0};
  if (!meta) meta = &none;
  if (write_run(h, (long)runs.nlinks + 1, sim, meta, RL_H5_APPEND) < 0 ||
      attr_reason(h->file, "stop_reason", "running") < 0)
    return rl_h5_fail(err, NULL, "cannot write the parameters to '%s'", path);
  if (H5Fstart_swmr_write(h->file) < 0) return rl_h5_fail(err, NULL, "cannot write '%s'", path);
  h->live = 1;
  return 0;
}

rl_h5 *rl_h5_create(const char *path, rl_h5_mode mode, rl_sim *sim,
                    const rl_h5_meta *meta, rl_err *err) {
  rl_h5_quiet(); /* errors come back as messages */
  rl_h5 *h = h5_new(path, sim, meta ? meta->record : 0, err);
  if (!h) return NULL;
  int rc;
  if (mode == RL_H5_APPEND) {
    long holder = 0;
    int lr = lock_path(path, 0, &h->lock_fd, &holder);
    if (lr == 0) rc = open_existing(h, sim, meta, err);
    else if (lr == 1) rc = refuse_held(err, path, "written", holder);
    else if (errno == ENOENT) rc = create_new(h, RL_H5_NEW, sim, meta, err);
    else rc = rl_err_set(err, RL_EIO, "cannot open '%s': %s", path, strerror(errno));
  } else {
    rc = create_new(h, mode, sim, meta, err);
  }
  if (rc) {
    abandon(h);
    return NULL;
  }
  return h;
}

/* ---------- records ---------- */

/* A write failed: no more, and the record axes back to the complete records
   (best effort), so that closing does not commit a partial record. */
static int write_failed(rl_h5 *h, rl_err *err, const char *what) {
  rl_h5_fail(err, NULL, "cannot write record %ld%s of '%s'", h->records + 1, what, h->path);
  h->failed = 1;
  const hsize_t n = (hsize_t)h->records;
  H5E_BEGIN_TRY {
    series_truncate(h->time, n);
    series_truncate(h->step, n);
    for (int c = 0; c < NCOMP; c++) series_truncate(h->energy[c], n);
    for (size_t i = 0; i < h->nrods; i++) {
      rod_out *r = &h->rods[i];
      series_truncate(r->positions, n);
      series_truncate(r->frames, n);
      series_truncate(r->velocities, n);
      series_truncate(r->segment_energy, n);
      for (int c = 0; c < NCOMP; c++) series_truncate(r->energy[c], n);
    }
    truncate_outside(h, n);
  } H5E_END_TRY;
  return -1;
}

/* What a record holds beyond the rods' own, asked of the sim before
   anything of the record is written (a callback may fail). Its flow
   evaluations are follow_record's too (the ranks that do not write). */
typedef struct outside_rec {
  rl_sim_work work;
  const rl_reaction *re;
  size_t nre;
  const double *more[NMORE];
  double power[3];
} outside_rec;

static int gather_outside(rl_h5 *h, rl_sim *sim, outside_rec *o, rl_err *err) {
  memset(o, 0, sizeof *o);
  if (h->has_work && rl_sim_work_get(sim, &o->work, err)) return -1;
  if (h->nclamps) {
    if (rl_sim_reactions(sim, &o->re, &o->nre, err)) return -1;
    if (o->nre != h->nclamps)
      return rl_err_set(err, RL_EIO, "'%s' was created for %zu clamps, the sim has %zu",
                        h->path, h->nclamps, o->nre), -1;
  }
  rl_sim_parts pt = {0};
  if (((h->more & RL_H5_PARTS) && rl_sim_velocity_parts(sim, &pt, err)) ||
      ((h->more & RL_H5_FORCES) &&
       rl_sim_power(sim, &o->power[0], &o->power[1], &o->power[2], err)))
    return -1;
  o->more[0] = pt.u_force, o->more[1] = pt.u_torque;
  o->more[3] = pt.w_force, o->more[4] = pt.w_torque;
  if ((h->more & RL_H5_PARTS) && !(o->more[2] = rl_sim_angular_velocities(sim, err))) return -1;
  if ((h->more & RL_H5_FORCES) &&
      (!(o->more[5] = rl_sim_forces(sim, err)) || !(o->more[6] = rl_sim_torques(sim, err))))
    return -1;
  return 0;
}

/* Phase 1 of record rec beyond the rods' own: /work, /reactions, and what
   meta->record asked for. */
static int write_outside(rl_h5 *h, const outside_rec *o, hsize_t rec) {
  if (h->has_work) {
    const rl_sim_work *w = &o->work;
    const double v[NWORK] = {w->load_power, w->motor_power, w->dissipation,
                             w->load_work, w->motor_work, w->contact_energy};
    for (int c = 0; c < NWORK; c++)
      if (series_write(h->work[c], H5T_NATIVE_DOUBLE, rec, 1, &v[c]) < 0) return -1;
  }
  if (h->nclamps) {
    const size_t K = o->nre;
    double *buf = malloc(9 * K * sizeof *buf);
    if (!buf) return -1;
    double *col[NREACT] = {buf, buf + 3 * K, buf + 6 * K, buf + 7 * K, buf + 8 * K};
    for (size_t q = 0; q < K; q++) {
      memcpy(col[0] + 3 * q, o->re[q].force, 3 * sizeof *buf);
      memcpy(col[1] + 3 * q, o->re[q].torque, 3 * sizeof *buf);
      col[2][q] = o->re[q].motor_torque, col[3][q] = o->re[q].rate, col[4][q] = o->re[q].power;
    }
    int bad = 0;
    for (int c = 0; c < NREACT && !bad; c++)
      bad = series_write(h->react[c], H5T_NATIVE_DOUBLE, rec, 1, col[c]) < 0;
    free(buf);
    if (bad) return -1;
  }
  for (size_t i = 0, off = 0; i < h->nrods; off += 3 * h->rods[i].n, i++)
    for (int c = 0; c < NMORE; c++)
      if (h->rods[i].more[c] >= 0 &&
          series_write(h->rods[i].more[c], H5T_NATIVE_DOUBLE, rec, 1, o->more[c] + off) < 0)
        return -1;
  for (int c = 0; c < 3; c++)
    if (h->power[c] >= 0 && series_write(h->power[c], H5T_NATIVE_DOUBLE, rec, 1, &o->power[c]) < 0)
      return -1;
  return 0;
}

int rl_h5_append(rl_h5 *h, rl_sim *sim, rl_err *err) {
  rl_h5_detail(NULL, 0);
  if (h->failed)
    return rl_err_set(err, RL_EIO, "no more records in '%s' after a failed write", h->path),
           -1;
  if (rl_sim_nrods(sim) != h->nrods)
    return rl_err_set(err, RL_EIO, "'%s' was created for %zu rods, the sim has %zu",
                      h->path, h->nrods, rl_sim_nrods(sim)), -1;
  if (rl_h5_note_changes(h, sim, err) < 0) return -1;
  const long long step = rl_sim_steps(sim);
  if (h->skip_first) {
    h->skip_first = 0;
    if (step == h->last_step) return 0; /* the file's last record is this state */
  }
  rl_energy total;
  const double *u = NULL;
  int rc = rl_sim_energy(sim, &total, h->per_rod, err);
  if (rc == RL_OK && !(u = rl_sim_velocities(sim, err))) rc = err ? err->code : RL_ECALLBACK;
  if (rc)
    return rl_err_wrap(err, rc, "cannot write record %ld of '%s'", h->records + 1, h->path), -1;
  const hsize_t rec = (hsize_t)h->records;
  const double t = rl_sim_time(sim);
  for (size_t i = 0; i < h->nrods; i++) {
    rl_rod *rod = rl_sim_rod(sim, i);
    if (rl_rod_n(rod) != h->rods[i].n)
      return rl_err_set(err, RL_EIO, "rod %zu has %zu nodes, '%s' was created for %zu",
                        i + 1, rl_rod_n(rod), h->path, h->rods[i].n), -1;
  }
  if ((size_t)h->records == h->times_cap) {
    size_t cap = h->times_cap ? 2 * h->times_cap : 64;
    double *tt = realloc(h->times, cap * sizeof *tt);
    if (!tt) return rl_err_set(err, RL_ENOMEM, "no memory for record %ld", h->records + 1), -1;
    h->times = tt;
    h->times_cap = cap;
  }
  for (size_t i = 0; i < h->nrods; i++) /* Omega may fail: before anything is written */
    if ((rc = rl_rod_segment_energy(rl_sim_rod(sim, i), t, h->rods[i].eseg, err)) != RL_OK)
      return rl_err_wrap(err, rc, "cannot write record %ld of '%s': Omega(s,t) of rod %zu "
                         "failed", h->records + 1, h->path, i + 1), -1;
  outside_rec out;
  if (gather_outside(h, sim, &out, err)) /* -1: the code is in err */
    return rl_err_wrap(err, err ? err->code : RL_EIO, "cannot write record %ld of '%s'",
                       h->records + 1, h->path), -1;
  /* phase 1: everything but /time, flushed */
  for (size_t i = 0; i < h->nrods; i++) {
    rl_rod *rod = rl_sim_rod(sim, i);
    rod_out *r = &h->rods[i];
    if (series_write(r->positions, H5T_NATIVE_DOUBLE, rec, 1, rl_rod_positions(rod)) < 0 ||
        series_write(r->frames, H5T_NATIVE_DOUBLE, rec, 1, rl_rod_frames(rod)) < 0 ||
        series_write(r->velocities, H5T_NATIVE_DOUBLE, rec, 1, u) < 0 ||
        series_write(r->segment_energy, H5T_NATIVE_DOUBLE, rec, 1, r->eseg) < 0 ||
        energy_append(r->energy, rec, &h->per_rod[i]) < 0)
      return write_failed(h, err, "");
    u += 3 * r->n;
  }
  if (write_outside(h, &out, rec) < 0) return write_failed(h, err, "");
  if (energy_append(h->energy, rec, &total) < 0 ||
      series_write(h->step, H5T_NATIVE_LLONG, rec, 1, &step) < 0 || flush(h) < 0)
    return write_failed(h, err, "");
  /* phase 2: the commit */
  if (series_write(h->time, H5T_NATIVE_DOUBLE, rec, 1, &t) < 0 || flush(h) < 0)
    return write_failed(h, err, " (/time)");
  h->times[h->records++] = t;
  h->last_step = (long)step;
  if (step > h->final_step) h->final_step = (long)step;
  return 0;
}

long rl_h5_records(const rl_h5 *h) { return h->records; }

void rl_h5_set_final_step(rl_h5 *h, long steps) { h->final_step = steps; }

/* ---------- the XDMF sidecar ---------- */

/* Characters that XML attribute values and text cannot hold verbatim. */
static void xml_escaped(FILE *f, const char *s) {
  for (; *s; s++) {
    switch (*s) {
    case '&': fputs("&amp;", f); break;
    case '<': fputs("&lt;", f); break;
    case '>': fputs("&gt;", f); break;
    case '"': fputs("&quot;", f); break;
    default: fputc(*s, f);
    }
  }
}

static void xdmf_list(FILE *f, const char *before, int rank, const unsigned long long *v) {
  fputs(before, f);
  for (int i = 0; i < rank; i++) fprintf(f, i ? " %llu" : "%llu", v[i]);
}

/*
** A slab of an HDF5 dataset in Xdmf3's own notation, which ParaView's
** default readers understand ("file:/dataset|start:stride:count:dims"; its
** HyperSlab items they do not): `count` of the dataset `space` from start.
*/
static void xdmf_slab(FILE *f, const char *ind, const char *file, const char *dset,
                      const char *dims, int rank, const unsigned long long *start,
                      const unsigned long long *count, const unsigned long long *space) {
  const unsigned long long ones[4] = {1, 1, 1, 1};
  fprintf(f, "%s<DataItem Dimensions=\"%s\" NumberType=\"Float\" Precision=\"8\" "
             "Format=\"HDF\">", ind, dims);
  xml_escaped(f, file);
  fprintf(f, ":%s", dset);
  xdmf_list(f, "|", rank, start);
  xdmf_list(f, ":", rank, ones);
  xdmf_list(f, ":", rank, count);
  xdmf_list(f, ":", rank, space);
  fputs("</DataItem>\n", f);
}

static void xdmf_rod(FILE *f, const rl_h5 *h, const char *file, size_t i, long rec) {
  const unsigned long long n = h->rods[i].n, R = (unsigned long long)h->records,
                           r = (unsigned long long)rec;
  const char *ind = "            ";
  char dset[64], dims[32];
  snprintf(dims, sizeof dims, "%llu 3", n);
  fprintf(f, "        <Grid Name=\"rod%zu\" GridType=\"Uniform\">\n", i + 1);
  if (rec == 0) {
    fprintf(f, "          <Topology TopologyType=\"Polyline\" NumberOfElements=\"1\" "
               "NodesPerElement=\"%llu\">\n%s<DataItem Dimensions=\"%llu\" NumberType=\"Int\" "
               "Format=\"XML\">", n, ind, n);
    for (unsigned long long k = 0; k < n; k++) fprintf(f, k ? " %llu" : "%llu", k);
    fputs("</DataItem>\n          </Topology>\n", f);
  } else { /* the node list once: the Topology of the first record's grid */
    fprintf(f, "          <xi:include xpointer=\"element(/1/1/1/1/%zu/1)\"/>\n", i + 2);
  }
  fputs("          <Geometry GeometryType=\"XYZ\">\n", f);
  const unsigned long long s3[3] = {r, 0, 0}, c3[3] = {1, n, 3}, d3[3] = {R, n, 3};
  snprintf(dset, sizeof dset, "/rod%zu/positions", i + 1);
  xdmf_slab(f, ind, file, dset, dims, 3, s3, c3, d3);
  fputs("          </Geometry>\n", f);
  fputs("          <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">\n", f);
  snprintf(dset, sizeof dset, "/rod%zu/velocities", i + 1);
  xdmf_slab(f, ind, file, dset, dims, 3, s3, c3, d3);
  fputs("          </Attribute>\n", f);
  /* D1 and D3 (the tangent): rows 0 and 2 of each node's frame */
  snprintf(dset, sizeof dset, "/rod%zu/frames", i + 1);
  for (unsigned long long row = 0; row <= 2; row += 2) {
    const unsigned long long s4[4] = {r, 0, row, 0}, c4[4] = {1, n, 1, 3}, d4[4] = {R, n, 3, 3};
    fprintf(f, "          <Attribute Name=\"D%llu\" AttributeType=\"Vector\" "
               "Center=\"Node\">\n", row + 1);
    xdmf_slab(f, ind, file, dset, dims, 4, s4, c4, d4);
    fputs("          </Attribute>\n", f);
  }
  for (int c = 0; c < NCOMP; c++) {
    const unsigned long long s1[1] = {r}, c1[1] = {1}, d1[1] = {R};
    fprintf(f, "          <Attribute Name=\"energy_%s\" AttributeType=\"Scalar\" "
               "Center=\"Grid\">\n", energy_names[c]);
    snprintf(dset, sizeof dset, "/rod%zu/energy/%s", i + 1, energy_names[c]);
    xdmf_slab(f, ind, file, dset, "1", 1, s1, c1, d1);
    fputs("          </Attribute>\n", f);
  }
  fputs("        </Grid>\n", f);
}

/*
** A temporal collection of records, each a spatial collection of the rods
** as polylines, whose node lists are given once (XInclude of the first
** record's Topology, the only sharing ParaView's default reader follows). The data stay in the .h5,
** referred to by file name (so the pair can be moved together). Written to
** a temporary file renamed into place: the sidecar is whole or absent.
*/
static int write_xdmf(const rl_h5 *h, rl_err *err) {
  char *xpath = xdmf_path(h->path), *tmp = xpath ? with_suffix(xpath, strlen(xpath), ".part")
                                                 : NULL;
  FILE *f = tmp ? fopen(tmp, "w") : NULL;
  if (!f) {
    rl_err_set(err, RL_EIO, "cannot write the ParaView file of '%s': %s", h->path,
               tmp ? strerror(errno) : "no memory");
    free(tmp);
    free(xpath);
    return -1;
  }
  const char *slash = strrchr(h->path, '/');
  const char *file = slash ? slash + 1 : h->path;
  fputs("<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\" "
        "xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n  <Domain>\n", f);
  fputs("    <Grid Name=\"run\" GridType=\"Collection\" CollectionType=\"Temporal\">\n", f);
  for (long rec = 0; rec < h->records; rec++) {
    fprintf(f, "      <Grid Name=\"record %ld\" GridType=\"Collection\" "
               "CollectionType=\"Spatial\">\n", rec + 1);
    fprintf(f, "        <Time Value=\"%.17g\"/>\n", h->times[rec]);
    for (size_t i = 0; i < h->nrods; i++) xdmf_rod(f, h, file, i, rec);
    fputs("      </Grid>\n", f);
  }
  fputs("    </Grid>\n  </Domain>\n</Xdmf>\n", f);
  int bad = ferror(f), e = errno;
  if (fclose(f) != 0 && !bad) {
    bad = 1;
    e = errno;
  }
  if (!bad && rename(tmp, xpath) != 0) {
    bad = 1;
    e = errno;
  }
  if (bad) {
    unlink(tmp);
    rl_err_set(err, RL_EIO, "cannot write '%s': %s", xpath, strerror(e));
  }
  free(tmp);
  free(xpath);
  return bad ? -1 : 0;
}

/* ---------- closing ---------- */

int rl_h5_close(rl_h5 *h, const char *stop_reason, rl_err *err) {
  if (!h) return 0;
  rl_h5_detail(NULL, 0);
  int rc = 0;
  if (!stop_reason) stop_reason = "";
  /* after a failed write, touching the metadata could break what is there */
  if (!h->failed &&
      (end_attrs(h->file, stop_reason, h->final_step, h->records, &h->stats) < 0 ||
       end_attrs(h->run, stop_reason, h->final_step, -1, &h->stats) < 0))
    rc = rl_h5_fail(err, NULL, "cannot write the stop reason to '%s'", h->path);
  close_ids(h);
  if (H5Fclose(h->file) < 0) {
    if (rc == 0) rc = rl_h5_fail(err, NULL, "cannot close '%s'", h->path);
  } else if (h->records > 0) {
    rl_err xerr;
    if (write_xdmf(h, &xerr) < 0)
      fprintf(stderr, "rodlab: warning: %s (the HDF5 file is complete)\n", xerr.msg);
  }
  free_h5(h); /* and the lock */
  return rc;
}

static int sink_record(void *ctx, rl_sim *sim, rl_err *err) {
  return rl_h5_append(ctx, sim, err) ? err->code : RL_OK;
}

static int sink_finish(void *ctx, rl_sim *sim, const char *why, rl_err *err) {
  rl_h5 *h = ctx;
  rl_h5_set_final_step(h, rl_sim_steps(sim));
  h->stats = rl_sim_stats_get(sim);
  return rl_h5_close(h, why, err) ? err->code : RL_OK;
}

/* What rl_h5_append evaluates of the sim for a record: the flow (in
   rl_sim_velocities), and the velocity parts (gather_outside) if recorded. */
static int follow_record(void *ctx, rl_sim *sim, rl_err *err) {
  const unsigned record = *(const unsigned *)ctx;
  rl_sim_parts pt;
  if (!rl_sim_velocities(sim, err)) return err->code;
  return (record & RL_H5_PARTS) ? rl_sim_velocity_parts(sim, &pt, err) : RL_OK;
}

static int follow_finish(void *ctx, rl_sim *sim, const char *why, rl_err *err) {
  (void)ctx, (void)sim, (void)why, (void)err;
  return RL_OK;
}

rl_sink rl_h5_follower_sink(const unsigned *record) {
  return (rl_sink){(void *)record, follow_record, follow_finish};
}

rl_sink rl_h5_sink(rl_h5 *h) {
  rl_sink s = {h, sink_record, sink_finish};
  return s;
}

/* ---------- restart ---------- */

/* Appends "; " and the formatted text to a list of differences. */
static void differ(char *buf, size_t len, const char *fmt, ...) RL_PRINTF(3, 4);
static void differ(char *buf, size_t len, const char *fmt, ...) {
  size_t at = strlen(buf);
  if (at + 3 >= len) return;
  if (at) {
    strcpy(buf + at, "; ");
    at += 2;
  }
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(buf + at, len - at, fmt, ap);
  va_end(ap);
}

/* What differs between the parameters a in the file and b in the sim. */
static void params_differ(char *buf, size_t len, size_t i, const rod_params *a,
                          const rod_params *b, long long from) {
  static const char *const mod_names[6] = {"a1", "a2", "a3", "b1", "b2", "b3"};
  for (int c = 0; c < 6; c++) {
    double x = c < 3 ? a->mod.a[c] : a->mod.b[c - 3], y = c < 3 ? b->mod.a[c] : b->mod.b[c - 3];
    if (memcmp(&x, &y, sizeof x))
      differ(buf, len, "rod %zu: %s = %.17g in the file (from step %lld), %.17g in the sim", i + 1,
             mod_names[c], x, from, y);
  }
  if (a->kind != b->kind)
    differ(buf, len, "rod %zu: Omega is %s in the file (from step %lld), %s in the sim", i + 1,
           kind_names[a->kind], from, kind_names[b->kind]);
  else if (memcmp(a->omega, b->omega, sizeof a->omega) || memcmp(a->wave, b->wave, sizeof a->wave))
    differ(buf, len, "rod %zu: the %s Omega differs from the file's (from step %lld)", i + 1,
           kind_names[a->kind], from);
  rod_params ta = *a, tb = *b; /* the tethers alone */
  ta.mod = tb.mod;
  ta.kind = tb.kind;
  memcpy(ta.omega, tb.omega, sizeof ta.omega);
  memcpy(ta.wave, tb.wave, sizeof ta.wave);
  if (!params_equal(&ta, &tb))
    differ(buf, len, "rod %zu: %zu tether(s) in the file (from step %lld), %zu in the sim, "
           "or their nodes, stiffnesses or anchors differ", i + 1, a->ntethers, from,
           b->ntethers);
}

int rl_h5_restore(rl_sim *sim, const char *path, long record, long *restored, rl_err *err) {
  if (restored) *restored = 0;
  rl_h5_quiet();
  /* SWMR: also the file of a run still writing it, or killed */
  hid_t f = H5Fopen(path, H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, H5P_DEFAULT);
  if (f < 0) return rl_h5_fail(err, NULL, "cannot open '%s'", path), RL_EIO;
  const size_t nr = rl_sim_nrods(sim);
  rl_sim_params p = rl_sim_params_get(sim);
  char diff[900] = "";
  double **state = calloc(nr, sizeof *state);
  long long step = -1;
  int rc = RL_EIO;
  double fp[4];
  hid_t time = H5Dopen2(f, "time", H5P_DEFAULT), steps = H5Dopen2(f, "step", H5P_DEFAULT);
  long records = time >= 0 ? series_len(time) : -1;
  if (!state) {
    rc = rl_err_set(err, RL_ENOMEM, "no memory to restore from '%s'", path);
    goto out;
  }
  if (records < 0 || steps < 0 || attr_read(f, "nrods", &fp[0], 1) < 0 ||
      attr_read(f, "mu", &fp[1], 1) < 0 || attr_read(f, "eps", &fp[2], 1) < 0 ||
      attr_read(f, "dt", &fp[3], 1) < 0) {
    rl_h5_fail(err, NULL, "'%s' is not a rodlab output file", path);
    goto out;
  }
  if (records == 0 && record < 0) { /* killed before its first record: start afresh */
    rc = RL_OK;
    goto out;
  }
  if (records == 0) {
    rl_err_set(err, RL_EIO, "'%s' has no complete record to restore", path);
    goto out;
  }
  if (record < 0) record = records - 1;
  if (record >= records) {
    rc = rl_err_set(err, RL_EINVAL, "record %ld: '%s' has records 1..%ld", record + 1, path,
                    records);
    goto out;
  }
  double t_rec = 0;
  if (series_read(steps, H5T_NATIVE_LLONG, (hsize_t)record, 1, &step) < 0 || step < 0 ||
      series_read(time, H5T_NATIVE_DOUBLE, (hsize_t)record, 1, &t_rec) < 0) {
    rl_h5_fail(err, NULL, "cannot read /step and /time of '%s'", path);
    goto out;
  }
  if (fp[0] != (double)nr)
    differ(diff, sizeof diff, "%.0f rods in the file, %zu in the sim", fp[0], nr);
  if (fp[1] != p.mu) differ(diff, sizeof diff, "mu = %.17g in the file, %.17g in the sim", fp[1], p.mu);
  if (fp[2] != p.eps) differ(diff, sizeof diff, "eps = %.17g in the file, %.17g in the sim", fp[2], p.eps);
  if (fp[3] != p.dt) differ(diff, sizeof diff, "dt = %.17g in the file, %.17g in the sim", fp[3], p.dt);
  for (size_t i = 0; i < nr && fp[0] == (double)nr; i++) {
    rl_rod *rod = rl_sim_rod(sim, i);
    const size_t n = rl_rod_n(rod);
    char name[32];
    snprintf(name, sizeof name, "rod%zu", i + 1);
    hid_t g = H5Gopen2(f, name, H5P_DEFAULT), ch[NCH];
    for (int c = 0; c < NCH; c++) ch[c] = -1;
    double fn = 0, fds = 0;
    long rows, row, t0;
    rod_params in_file = {0}, here;
    int ok = g >= 0 && attr_read(g, "n", &fn, 1) == 0 && attr_read(g, "ds", &fds, 1) == 0 &&
             changes_open(g, ch) == 0 && changes_scan(ch, step, &rows, &row, &t0) == 0 &&
             changes_read(ch, row, t0, &in_file) == 0;
    if (ok && fn == (double)n && fds == rl_rod_ds(rod)) {
      long long from = 0;
      series_read(ch[CH_STEP], H5T_NATIVE_LLONG, (hsize_t)row, 1, &from);
      if (params_of(rod, &here) == 0) {
        params_differ(diff, sizeof diff, i, &in_file, &here, from);
        params_free(&here);
      }
      state[i] = malloc(12 * n * sizeof **state);
      hid_t x = H5Dopen2(g, "positions", H5P_DEFAULT), d = H5Dopen2(g, "frames", H5P_DEFAULT);
      ok = state[i] && x >= 0 && d >= 0 &&
           series_read(x, H5T_NATIVE_DOUBLE, (hsize_t)record, 1, state[i]) == 0 &&
           series_read(d, H5T_NATIVE_DOUBLE, (hsize_t)record, 1, state[i] + 3 * n) == 0;
      H5E_BEGIN_TRY {
        H5Dclose(x);
        H5Dclose(d);
      } H5E_END_TRY;
    } else if (ok) {
      differ(diff, sizeof diff, "rod %zu: n = %.0f, ds = %.17g in the file; n = %zu, ds = "
             "%.17g in the sim", i + 1, fn, fds, n, rl_rod_ds(rod));
    }
    params_free(&in_file);
    H5E_BEGIN_TRY {
      for (int c = 0; c < NCH; c++) H5Dclose(ch[c]);
      H5Gclose(g);
    } H5E_END_TRY;
    if (!ok) {
      rl_h5_fail(err, NULL, "cannot read rod %zu of record %ld of '%s'", i + 1, record + 1,
                 path);
      goto out;
    }
  }
  if (diff[0]) {
    rc = rl_err_set(err, RL_EINVAL, "cannot restore record %ld of '%s' into this sim: %s",
                    record + 1, path, diff);
    goto out;
  }
  for (size_t i = 0; i < nr; i++) {
    rl_rod *rod = rl_sim_rod(sim, i);
    const size_t n = rl_rod_n(rod);
    memcpy(rl_rod_positions_mut(rod), state[i], 3 * n * sizeof **state);
    memcpy(rl_rod_frames_mut(rod), state[i] + 3 * n, 9 * n * sizeof **state);
  }
  rc = rl_sim_set_clock(sim, (long)step, t_rec, err);
  if (rc == RL_OK && restored) *restored = record + 1;
out:
  for (size_t i = 0; state && i < nr; i++) free(state[i]);
  free(state);
  H5E_BEGIN_TRY {
    H5Dclose(time);
    H5Dclose(steps);
    H5Fclose(f);
  } H5E_END_TRY;
  return rc;
}
