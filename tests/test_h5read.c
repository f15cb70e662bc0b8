/*
** The reader against crafted files (h5read.h): a file must not make it
** read another file (external links, external storage, virtual datasets),
** a claimed shape must not make a size wrap, a corrupted global heap
** collection must be refused rather than read past or looped over, a
** shape that claims more values than the file stores must not make it
** allocate them, and an empty name is no name. Each file is made with the
** HDF5 API here.
**
** `test_h5read craft RUN.h5 DIR` writes instead the crafted and malformed
** variants of a rodlab output file RUN.h5 into DIR, for tests/cli/test_crafted.sh.
*/
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

#include <hdf5.h>

#include "check.h"
#include "io/h5read.h"

#define SECRET "test_h5read_secret.h5"
#define RAW "test_h5read_secret.raw"

static const double secret[4] = {11, 22, 33, 44};

/* A file with one dataset /x of the secret values, and the same as raw bytes. */
static void write_secret(void) {
  hid_t f = H5Fcreate(SECRET, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  hsize_t n = 4;
  hid_t sp = H5Screate_simple(1, &n, NULL);
  hid_t d = H5Dcreate2(f, "x", H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, secret);
  H5Dclose(d);
  H5Sclose(sp);
  H5Fclose(f);
  FILE *raw = fopen(RAW, "wb");
  fwrite(secret, sizeof secret, 1, raw);
  fclose(raw);
}

/* rl_h5file_read of name must fail with a message containing text. */
static void refused(rl_h5file *f, const char *name, const char *text) {
  double buf[4] = {0};
  rl_err err = {0};
  int rank;
  size_t dims[RL_H5_MAXRANK];
  int rc = rl_h5file_dims(f, name, &rank, dims, &err);
  if (rc == 0) rc = rl_h5file_read(f, name, buf, 4, &err);
  CHECK(rc < 0 && strstr(err.msg, text), "%s: rc %d, '%s' lacks '%s'", name, rc, err.msg, text);
  CHECK(buf[0] != secret[0], "%s: the other file's values were read", name);
}

static void test_other_files(void) {
  const char *path = "test_h5read_links.h5";
  write_secret();
  hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  H5Lcreate_external(SECRET, "/x", f, "ext", H5P_DEFAULT, H5P_DEFAULT);
  H5Lcreate_soft("/ext", f, "soft_to_ext", H5P_DEFAULT, H5P_DEFAULT);
  H5Lcreate_external(SECRET, "/", f, "extgroup", H5P_DEFAULT, H5P_DEFAULT);
  hsize_t n = 4;
  hid_t sp = H5Screate_simple(1, &n, NULL);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_external(dcpl, RAW, 0, sizeof secret);
  hid_t d = H5Dcreate2(f, "stored_elsewhere", H5T_IEEE_F64LE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Dclose(d);
  H5Pclose(dcpl);
  dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_virtual(dcpl, sp, SECRET, "/x", sp);
  d = H5Dcreate2(f, "virtual", H5T_IEEE_F64LE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Dclose(d);
  H5Pclose(dcpl);
  H5Sclose(sp);
  H5Fclose(f);

  rl_err err;
  rl_h5file *r = rl_h5file_open(path, &err);
  CHECK(r != NULL, "%s", err.msg);
  if (!r) return;
  refused(r, "/ext", "is an external link (to test_h5read_secret.h5:/x): not followed");
  refused(r, "/soft_to_ext", "external link");
  refused(r, "/extgroup/x", "external link");
  refused(r, "/stored_elsewhere", "keeps its values in other files (external storage)");
  refused(r, "/virtual", "keeps its values in other files (a virtual dataset)");
  size_t count;
  CHECK(rl_h5file_nmembers(r, "/", &count, &err) == 0 && count == 5, "members: %zu", count);
  for (size_t i = 0; i < count; i++) {
    char name[64];
    int kind;
    if (rl_h5file_member(r, "/", i, name, sizeof name, &kind, &err) < 0) {
      CHECK(0, "member %zu: %s", i, err.msg);
    } else if (strncmp(name, "ext", 3) == 0 || strcmp(name, "soft_to_ext") == 0) {
      CHECK(kind == RL_H5_OTHER, "the link %s is listed as 'other', not followed", name);
    }
  }
  /* the same names and kinds in one pass */
  char text[256];
  size_t ends[8], nn, total;
  int kinds[8];
  CHECK(rl_h5file_member_names(r, "/", NULL, 0, NULL, NULL, 0, &nn, &total, &err) == 0 &&
        nn == count && total < sizeof text, "member names: %zu, %s", nn, err.msg);
  CHECK(rl_h5file_member_names(r, "/", text, sizeof text, ends, kinds, 8, &nn, &total, &err) == 0,
        "%s", err.msg);
  for (size_t i = 0, start = 0; i < nn && i < count; start = ends[i], i++) {
    char name[64];
    int kind;
    rl_h5file_member(r, "/", i, name, sizeof name, &kind, &err);
    CHECK(strlen(name) == ends[i] - start && memcmp(name, text + start, ends[i] - start) == 0 &&
          kind == kinds[i], "member %zu: %s (%d), %.*s (%d)", i, name, kind,
          (int)(ends[i] - start), text + start, kinds[i]);
  }
  rl_h5file_close(r);
}

/* Shapes whose sizes would wrap, and a name that is empty. */
static void test_sizes(void) {
  const char *path = "test_h5read_sizes.h5";
  hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  hsize_t huge[2] = {(hsize_t)1 << 32, (hsize_t)1 << 32}, chunk[2] = {1, 1};
  hid_t sp = H5Screate_simple(2, huge, NULL);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 2, chunk); /* nothing is allocated until written */
  hid_t d = H5Dcreate2(f, "huge", H5T_IEEE_F64LE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Dclose(d);
  H5Sclose(sp);
  hsize_t empty[3] = {(hsize_t)1 << 62, 0, (hsize_t)1 << 62};
  sp = H5Screate_simple(3, empty, NULL);
  hsize_t chunk3[3] = {1, 1, 1};
  H5Pset_chunk(dcpl, 3, chunk3);
  d = H5Dcreate2(f, "empty", H5T_IEEE_F64LE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Dclose(d);
  H5Sclose(sp);
  H5Pclose(dcpl);
  H5Fclose(f);

  rl_err err = {0};
  rl_h5file *r = rl_h5file_open(path, &err);
  CHECK(r != NULL, "%s", err.msg);
  if (!r) return;
  int rank;
  size_t dims[RL_H5_MAXRANK];
  CHECK(rl_h5file_dims(r, "/huge", &rank, dims, &err) < 0 &&
        strstr(err.msg, "has more values than memory can hold"), "(2^32, 2^32): %s", err.msg);
  CHECK(rl_h5file_dims(r, "/empty", &rank, dims, &err) == 0 && rank == 3 && dims[1] == 0,
        "(2^62, 0, 2^62) has no values: %s", err.msg);
  double v;
  CHECK(rl_h5file_read(r, "/empty", &v, 0, &err) == 0, "reading no values: %s", err.msg);
  CHECK(rl_h5file_dims(r, "", &rank, dims, &err) < 0 && strstr(err.msg, "no dataset ''"),
        "the empty name: %s", err.msg);
  size_t count;
  CHECK(rl_h5file_nattrs(r, "", &count, &err) < 0, "the empty name has no attributes");
  rl_h5file_close(r);
}

/* A file with a string attribute, as rodlab writes them (variable length,
   in the global heap); returns the offset of its collection, or -1. */
static long write_string_file(const char *path, unsigned char *bytes, size_t *len) {
  hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  hid_t sp = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(f, "note", type, sp, H5P_DEFAULT, H5P_DEFAULT);
  const char *text = "a string in the global heap";
  H5Awrite(a, type, &text);
  H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(type);
  H5Fclose(f);
  FILE *in = fopen(path, "rb");
  *len = fread(bytes, 1, 1 << 16, in);
  fclose(in);
  for (size_t at = 0; at + 4 < *len; at++)
    if (memcmp(bytes + at, "GCOL", 4) == 0) return (long)at;
  return -1;
}

/* The attribute of a file whose collection got bytes at offset at. */
static void corrupted_collection(const char *what, size_t at, uint64_t value) {
  static unsigned char bytes[1 << 16];
  const char *path = "test_h5read_gcol.h5";
  size_t len;
  long gcol = write_string_file(path, bytes, &len);
  CHECK(gcol > 0, "the string attribute is in a global heap collection");
  if (gcol <= 0) return;
  memcpy(bytes + gcol + at, &value, 8); /* little-endian, as the file */
  FILE *out = fopen(path, "wb");
  fwrite(bytes, 1, len, out);
  fclose(out);
  rl_err err = {0};
  rl_h5file *r = rl_h5file_open(path, &err);
  int kind;
  size_t n;
  int rc = r ? rl_h5file_attr_info(r, "/", "note", &kind, &n, &err) : -1;
  CHECK(rc < 0 && strstr(err.msg, "corrupted global heap collection"), "%s: %s", what, err.msg);
  rl_h5file_close(r);
}

static void test_global_heap(void) {
  static unsigned char bytes[1 << 16];
  size_t len;
  rl_err err = {0};
  write_string_file("test_h5read_gcol.h5", bytes, &len);
  rl_h5file *r = rl_h5file_open("test_h5read_gcol.h5", &err);
  char s[64];
  CHECK(r && rl_h5file_attr_string(r, "/", "note", s, sizeof s, &err) == 0 &&
        strcmp(s, "a string in the global heap") == 0, "the intact file reads: %s", err.msg);
  rl_h5file_close(r);
  /* the collection header (16 bytes), then object 1: index, references,
     reserved, size (at 16 + 8) */
  corrupted_collection("an object larger than its collection", 24, (uint64_t)1 << 24);
  corrupted_collection("a collection smaller than the minimum", 8, 64);
  /* object 1 is 16 + 32 bytes, then the free space, object 0: its size at
     16 + 48 + 8; 0 once made HDF5 loop forever */
  corrupted_collection("a free space of size 0", 72, 0);
}

/* A 1-D (or scalar, n = 0) string dataset of type t holding data. */
static void string_dataset(hid_t f, const char *name, hid_t t, hsize_t n, const void *data) {
  hid_t sp = n ? H5Screate_simple(1, &n, NULL) : H5Screate(H5S_SCALAR);
  hid_t d = H5Dcreate2(f, name, t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  H5Dclose(d);
  H5Sclose(sp);
}

/* Reads the strings of dataset name as the Lua binding does (sizes, then
   the text) and joins them with '|' into out; -1 and err on failure. */
static int joined(rl_h5file *r, const char *name, char *out, size_t len, rl_err *err) {
  size_t n, total;
  if (rl_h5file_strings(r, name, NULL, 0, NULL, 0, &n, &total, err) < 0) return -1;
  char *text = malloc(total + 1);
  size_t *ends = malloc((n + 1) * sizeof *ends);
  int rc = rl_h5file_strings(r, name, text, total, ends, n, &n, &total, err);
  out[0] = '\0';
  for (size_t i = 0, start = 0; rc == 0 && i < n; start = ends[i], i++)
    snprintf(out + strlen(out), len - strlen(out), "%s%.*s", i ? "|" : "", (int)(ends[i] - start),
             text + start);
  free(text);
  free(ends);
  return rc;
}

/* String datasets: variable length in UTF-8 and ASCII, fixed length with and
   without padding, a scalar; a 2-D one and numbers are refused. */
static void test_strings(void) {
  const char *path = "test_h5read_strings.h5";
  hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  hid_t vl = H5Tcopy(H5T_C_S1);
  H5Tset_size(vl, H5T_VARIABLE);
  const char *ascii[] = {"done", "", "failed"};
  string_dataset(f, "ascii", vl, 3, ascii);
  string_dataset(f, "scalar", vl, 0, &ascii[2]);
  H5Tset_cset(vl, H5T_CSET_UTF8);
  const char *utf8[] = {"na\xc3\xafve", "\xc2\xb5m"};
  string_dataset(f, "utf8", vl, 2, utf8);
  hid_t fixed = H5Tcopy(H5T_C_S1);
  H5Tset_size(fixed, 4);
  H5Tset_strpad(fixed, H5T_STR_NULLPAD);
  string_dataset(f, "fixed", fixed, 3, "ab\0\0abcdx\0\0\0");
  hsize_t dims[2] = {2, 2};
  hid_t sp = H5Screate_simple(2, dims, NULL);
  hid_t d = H5Dcreate2(f, "matrix", fixed, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dclose(d);
  H5Sclose(sp);
  double x = 1;
  hsize_t one = 1;
  sp = H5Screate_simple(1, &one, NULL);
  d = H5Dcreate2(f, "number", H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &x);
  H5Dclose(d);
  H5Sclose(sp);
  H5Tclose(vl);
  H5Tclose(fixed);
  H5Fclose(f);

  rl_err err = {0};
  rl_h5file *r = rl_h5file_open(path, &err);
  CHECK(r != NULL, "open: %s", err.msg);
  if (!r) return;
  char out[256];
  CHECK(rl_h5file_is_string(r, "ascii", &err) == 1 && rl_h5file_is_string(r, "number", &err) == 0,
        "is_string tells strings from numbers");
  CHECK(joined(r, "ascii", out, sizeof out, &err) == 0 && strcmp(out, "done||failed") == 0,
        "variable-length ASCII: '%s' %s", out, err.msg);
  CHECK(joined(r, "utf8", out, sizeof out, &err) == 0 &&
        strcmp(out, "na\xc3\xafve|\xc2\xb5m") == 0, "variable-length UTF-8: '%s' %s", out, err.msg);
  CHECK(joined(r, "fixed", out, sizeof out, &err) == 0 && strcmp(out, "ab|abcd|x") == 0,
        "fixed length, padded and full: '%s' %s", out, err.msg);
  CHECK(joined(r, "scalar", out, sizeof out, &err) == 0 && strcmp(out, "failed") == 0,
        "a scalar string: '%s' %s", out, err.msg);
  size_t n, total;
  CHECK(rl_h5file_strings(r, "matrix", NULL, 0, NULL, 0, &n, &total, &err) < 0 &&
        strstr(err.msg, "is not a list of strings"), "a 2-D string dataset is refused: %s", err.msg);
  CHECK(rl_h5file_strings(r, "number", NULL, 0, NULL, 0, &n, &total, &err) < 0 &&
        strstr(err.msg, "is not a list of strings"), "numbers are refused: %s", err.msg);
  char small[4];
  size_t ends[3];
  CHECK(rl_h5file_strings(r, "ascii", small, sizeof small, ends, 3, &n, &total, &err) < 0 &&
        strstr(err.msg, "changed while it was read"), "a buffer too small is an error: %s", err.msg);
  rl_h5file_close(r);
}

/* A 1-D dataset of doubles claiming n values, of which the first `written`
   are written (chunked by chunk, contiguous if chunk is 0). */
static void claiming(hid_t f, const char *name, hsize_t n, hsize_t chunk, hsize_t written) {
  hsize_t max = H5S_UNLIMITED;
  hid_t sp = H5Screate_simple(1, &n, chunk ? &max : NULL);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (chunk) H5Pset_chunk(dcpl, 1, &chunk);
  hid_t d = H5Dcreate2(f, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  if (written) {
    double *v = malloc(written * sizeof *v);
    for (hsize_t i = 0; i < written; i++) v[i] = (double)i;
    hsize_t start = 0;
    hid_t mem = H5Screate_simple(1, &written, NULL);
    H5Sselect_hyperslab(sp, H5S_SELECT_SET, &start, NULL, &written, NULL);
    H5Dwrite(d, H5T_NATIVE_DOUBLE, mem, sp, H5P_DEFAULT, v);
    H5Sclose(mem);
    free(v);
  }
  H5Dclose(d);
  H5Pclose(dcpl);
  H5Sclose(sp);
}

/* Reads dataset name as the Lua binding does: its shape, then a buffer of
   that many values (never more than 1e8: this test must not exhaust the
   machine); returns the values read, or -1 with err. */
static long read_as_binding(rl_h5file *r, const char *name, double *first, rl_err *err) {
  int rank;
  size_t dims[RL_H5_MAXRANK], count = 1;
  if (rl_h5file_dims(r, name, &rank, dims, err) < 0) return -1;
  for (int i = 0; i < rank; i++) count *= dims[i];
  if (count > 100000000) {
    snprintf(err->msg, sizeof err->msg, "the shape of %zu values was accepted", count);
    return -1;
  }
  double *buf = malloc((count ? count : 1) * sizeof *buf);
  int rc = rl_h5file_read(r, name, buf, count, err);
  if (rc == 0 && count > 0) *first = buf[count - 1];
  free(buf);
  return rc < 0 ? -1 : (long)count;
}

/* Shapes claiming far more values than are stored (a 0.5 MB file claiming
   5e7 or 1e9 doubles) are refused before anything is allocated: the peak
   memory stays far below what the claims imply. A file that stores what it
   claims, or all but the chunk a killed run was writing, reads. */
static void test_claims(void) {
  const char *path = "test_h5read_claims.h5";
  hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  claiming(f, "nothing_stored", 50000000, 1024, 0);
  claiming(f, "half_a_megabyte", 50000000, 1024, 65536);
  claiming(f, "a_billion", 1000000000, 1024, 65536);
  claiming(f, "contiguous_unwritten", 50000000, 0, 0);
  claiming(f, "all_stored", 5000, 1024, 5000);
  claiming(f, "last_chunk_missing", 5000, 1024, 4096);
  claiming(f, "contiguous", 5000, 0, 5000);
  hid_t vl = H5Tcopy(H5T_C_S1);
  H5Tset_size(vl, H5T_VARIABLE);
  hsize_t n = 100000000, max = H5S_UNLIMITED, chunk = 1024;
  hid_t sp = H5Screate_simple(1, &n, &max);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 1, &chunk);
  hid_t d = H5Dcreate2(f, "strings", vl, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Dclose(d);
  H5Pclose(dcpl);
  H5Sclose(sp);
  H5Tclose(vl);
  H5Fclose(f);

  rl_err err = {0};
  rl_h5file *r = rl_h5file_open(path, &err);
  CHECK(r != NULL, "open: %s", err.msg);
  if (!r) return;
  static const char *const refused_names[] = {"nothing_stored", "half_a_megabyte", "a_billion",
                                              "contiguous_unwritten"};
  for (size_t i = 0; i < sizeof refused_names / sizeof *refused_names; i++) {
    char name[64];
    double last = 0;
    snprintf(name, sizeof name, "/%s", refused_names[i]);
    long got = read_as_binding(r, name, &last, &err);
    CHECK(got < 0 && strstr(err.msg, "values but stores at most") && strstr(err.msg, name),
          "%s: %ld values, '%s'", name, got, err.msg);
  }
  double last = 0;
  CHECK(read_as_binding(r, "/all_stored", &last, &err) == 5000 && last == 4999,
        "a dataset that stores its values reads: %s", err.msg);
  CHECK(read_as_binding(r, "/contiguous", &last, &err) == 5000 && last == 4999,
        "a contiguous one too: %s", err.msg);
  CHECK(read_as_binding(r, "/last_chunk_missing", &last, &err) == 5000 && last == 0,
        "a dataset whose last chunk was not written reads it as fill values: %s", err.msg);
  size_t count, total;
  CHECK(rl_h5file_strings(r, "/strings", NULL, 0, NULL, 0, &count, &total, &err) < 0 &&
        strstr(err.msg, "values but stores at most"), "1e8 unstored strings: %s", err.msg);
  rl_h5file_close(r);
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  /* the claims would take 400 MB (5e7 doubles) and 8 GB (1e9) */
  CHECK(ru.ru_maxrss < 200 * 1024, "peak memory %ld KiB", ru.ru_maxrss);
}

/*
** {==================================================================
** Crafted variants of a rodlab output file
** ===================================================================
*/

enum { DEL_ATTR, STR_ATTR, NUM_ATTR, DEL_LINK, NUM_DATA, STR_DATA, CLAIM };

/* One variant: what is done to which object. For NUM_ATTR, nv values v;
   for NUM_DATA, a dataset of rank dims (0: a scalar) of 0.5s; for CLAIM,
   a chunked dataset of that shape with no value written. */
typedef struct variant {
  const char *name;
  int op;
  const char *obj, *what; /* the object, and the attribute or the link (in obj) */
  int nv;
  double v[3];
  int rank;
  hsize_t dims[3];
} variant;

static const variant variants[] = {
  {"mu-string", STR_ATTR, "/", "mu"},
  {"mu-two", NUM_ATTR, "/", "mu", 2, {1, 2}},
  {"eps-string", STR_ATTR, "/", "eps"},
  {"dt-missing", DEL_ATTR, "/", "dt"},
  {"dt-string", STR_ATTR, "/", "dt"},
  {"units-number", NUM_ATTR, "/", "units", 1, {7}},
  {"units-unknown", STR_ATTR, "/", "units"},
  {"method-number", NUM_ATTR, "/", "method", 1, {3}},
  {"records-string", STR_ATTR, "/", "records"},
  {"final_step-string", STR_ATTR, "/", "final_step"},
  {"stop_reason-number", NUM_ATTR, "/", "stop_reason", 1, {1}},
  {"version-numbers", NUM_ATTR, "/", "rodlab_version", 3, {1, 2, 3}},
  {"scenario-number", NUM_ATTR, "/", "scenario_path", 1, {4}},
  {"param-list", NUM_ATTR, "/params", "extra", 3, {1, 2, 3}},
  {"n-missing", DEL_ATTR, "/rod1", "n"},
  {"n-string", STR_ATTR, "/rod1", "n"},
  {"n-negative", NUM_ATTR, "/rod1", "n", 1, {-5}},
  {"n-fraction", NUM_ATTR, "/rod1", "n", 1, {2.5}},
  {"n-huge", NUM_ATTR, "/rod1", "n", 1, {1e9}},
  {"ds-string", STR_ATTR, "/rod1", "ds"},
  {"a1-string", STR_ATTR, "/rod1", "a1"},
  {"omega_kind-number", NUM_ATTR, "/rod1", "omega_kind", 1, {1}},
  {"omega-one", NUM_ATTR, "/rod1", "omega", 1, {1}},
  {"omega-missing", DEL_ATTR, "/rod1", "omega"},
  {"kappa1-missing", DEL_ATTR, "/rod2", "kappa1"},
  {"sigma-string", STR_ATTR, "/rod2", "sigma"},
  {"tether_node-string", STR_ATTR, "/rod1", "tether_node"},
  {"tether_node-fraction", NUM_ATTR, "/rod1", "tether_node", 1, {1.5}},
  {"tether_stiffness-missing", DEL_ATTR, "/rod1", "tether_stiffness"},
  {"tether_anchor-one", NUM_ATTR, "/rod1", "tether_anchor", 1, {0}},
  {"ntethers-three", NUM_ATTR, "/rod1", "ntethers", 1, {3}},
  {"ntethers-string", STR_ATTR, "/rod1", "ntethers"},
  {"velocity-units-number", NUM_ATTR, "/rod1/velocities", "units", 1, {1}},
  {"time-missing", DEL_LINK, "/", "time"},
  {"time-strings", STR_DATA, "/", "time"},
  {"time-2d", NUM_DATA, "/", "time", 0, {0}, 2, {4, 2}},
  {"time-empty", NUM_DATA, "/", "time", 0, {0}, 1, {0}},
  {"time-scalar", NUM_DATA, "/", "time", 0, {0}, 0},
  {"time-short", NUM_DATA, "/", "time", 0, {0}, 1, {2}},
  {"time-claims-5e7", CLAIM, "/", "time", 0, {0}, 1, {50000000}},
  {"step-2d", NUM_DATA, "/", "step", 0, {0}, 2, {4, 4}},
  {"energy-dataset", NUM_DATA, "/", "energy", 0, {0}, 1, {4}},
  {"energy-total-missing", DEL_LINK, "/energy", "total"},
  {"energy-total-strings", STR_DATA, "/energy", "total"},
  {"energy-total-short", NUM_DATA, "/energy", "total", 0, {0}, 1, {2}},
  {"rod1-energy-total-missing", DEL_LINK, "/rod1/energy", "total"},
  {"rod1-dataset", NUM_DATA, "/", "rod1", 0, {0}, 1, {4}},
  {"positions-missing", DEL_LINK, "/rod1", "positions"},
  {"positions-strings", STR_DATA, "/rod1", "positions"},
  {"positions-2d", NUM_DATA, "/rod1", "positions", 0, {0}, 2, {4, 20}},
  {"positions-xy", NUM_DATA, "/rod1", "positions", 0, {0}, 3, {4, 20, 2}},
  {"positions-7-nodes", NUM_DATA, "/rod1", "positions", 0, {0}, 3, {4, 7, 3}},
  {"positions-2-records", NUM_DATA, "/rod1", "positions", 0, {0}, 3, {2, 20, 3}},
  {"positions-no-records", NUM_DATA, "/rod1", "positions", 0, {0}, 3, {0, 20, 3}},
  {"positions-claims-5e7", CLAIM, "/rod1", "positions", 0, {0}, 3, {50000000, 20, 3}},
  {"velocities-missing", DEL_LINK, "/rod1", "velocities"},
  {"velocities-xy", NUM_DATA, "/rod1", "velocities", 0, {0}, 3, {4, 20, 2}},
  {"forces-xy", NUM_DATA, "/rod1", "forces", 0, {0}, 3, {4, 20, 2}},
  {"torques-short", NUM_DATA, "/rod1", "torques", 0, {0}, 3, {2, 20, 3}},
};

static int copy_file(const char *from, const char *to, long len) {
  FILE *in = fopen(from, "rb"), *out = fopen(to, "wb");
  char buf[1 << 16];
  size_t n;
  long done = 0;
  while (in && out && (len < 0 || done < len) &&
         (n = fread(buf, 1, len < 0 || len - done > (long)sizeof buf ? sizeof buf
                                                                     : (size_t)(len - done), in)) > 0) {
    fwrite(buf, 1, n, out);
    done += (long)n;
  }
  int rc = in && out ? 0 : -1;
  if (in) fclose(in);
  if (out && fclose(out) != 0) rc = -1;
  return rc;
}

static void apply(hid_t f, const variant *v) {
  hid_t o = H5Oopen(f, v->obj, H5P_DEFAULT);
  if (v->op == DEL_ATTR || v->op == STR_ATTR || v->op == NUM_ATTR) H5Adelete(o, v->what);
  if (v->op == DEL_LINK || v->op == NUM_DATA || v->op == STR_DATA || v->op == CLAIM)
    H5Ldelete(o, v->what, H5P_DEFAULT);
  hid_t type = -1, space = -1, d = -1;
  if (v->op == STR_ATTR || v->op == STR_DATA) {
    static const char *const text[] = {"x", "y", "z", "w"};
    hsize_t n = 4;
    type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, H5T_VARIABLE);
    space = v->op == STR_ATTR ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, NULL);
    if (v->op == STR_ATTR) {
      hid_t a = H5Acreate2(o, v->what, type, space, H5P_DEFAULT, H5P_DEFAULT);
      H5Awrite(a, type, text);
      H5Aclose(a);
    } else {
      d = H5Dcreate2(o, v->what, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, text);
    }
  } else if (v->op == NUM_ATTR) {
    hsize_t n = (hsize_t)v->nv;
    space = n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, NULL);
    hid_t a = H5Acreate2(o, v->what, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_DOUBLE, v->v);
    H5Aclose(a);
  } else if (v->op == NUM_DATA) {
    hsize_t count = 1;
    for (int i = 0; i < v->rank; i++) count *= v->dims[i];
    double *x = malloc((count ? count : 1) * sizeof *x);
    for (hsize_t i = 0; i < count; i++) x[i] = 0.5;
    space = v->rank ? H5Screate_simple(v->rank, v->dims, NULL) : H5Screate(H5S_SCALAR);
    d = H5Dcreate2(o, v->what, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (count) H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, x);
    free(x);
  } else if (v->op == CLAIM) {
    hsize_t chunk[3] = {64, 1, 1};
    for (int i = 1; i < v->rank; i++) chunk[i] = v->dims[i];
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, v->rank, chunk);
    hsize_t max[3] = {H5S_UNLIMITED, v->dims[1], v->dims[2]}; /* an index of no chunks */
    space = H5Screate_simple(v->rank, v->dims, max);
    d = H5Dcreate2(o, v->what, H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    H5Pclose(dcpl);
  }
  if (d >= 0) H5Dclose(d);
  if (space >= 0) H5Sclose(space);
  if (type >= 0) H5Tclose(type);
  H5Oclose(o);
}

/* The variants of run, and files that are not rodlab's, into dir. */
static int craft(const char *run, const char *dir) {
  char path[4096];
  for (size_t i = 0; i < sizeof variants / sizeof *variants; i++) {
    snprintf(path, sizeof path, "%s/%s.h5", dir, variants[i].name);
    if (copy_file(run, path, -1) < 0) return 1;
    hid_t f = H5Fopen(path, H5F_ACC_RDWR, H5P_DEFAULT);
    if (f < 0) return 1;
    apply(f, &variants[i]);
    if (H5Fclose(f) < 0) return 1;
  }
  FILE *in = fopen(run, "rb");
  if (!in || fseek(in, 0, SEEK_END) != 0) return 1;
  long len = ftell(in);
  fclose(in);
  snprintf(path, sizeof path, "%s/truncated.h5", dir);
  if (copy_file(run, path, len / 2) < 0) return 1;
  snprintf(path, sizeof path, "%s/superblock-only.h5", dir);
  if (copy_file(run, path, 96) < 0) return 1;
  snprintf(path, sizeof path, "%s/empty-hdf5.h5", dir);
  hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0 || H5Fclose(f) < 0) return 1;
  snprintf(path, sizeof path, "%s/foreign.h5", dir);
  f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  claiming(f, "x", 10, 0, 10);
  if (f < 0 || H5Fclose(f) < 0) return 1;
  return 0;
}

/* }================================================================== */

int main(int argc, char **argv) {
  if (argc == 4 && strcmp(argv[1], "craft") == 0) {
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL); /* an attribute to replace may be absent */
    return craft(argv[2], argv[3]);
  }
  rl_h5_quiet();
  test_other_files();
  test_sizes();
  test_global_heap();
  test_strings();
  test_claims();
  return check_report("test_h5read");
}
