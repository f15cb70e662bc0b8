/*
** The reader against crafted files (h5read.h): a file must not make it
** read another file (external links, external storage, virtual datasets),
** a claimed shape must not make a size wrap, a corrupted global heap
** collection must be refused rather than read past or looped over, and an
** empty name is no name. Each file is made with the HDF5 API here.
*/
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

int main(void) {
  rl_h5_quiet();
  test_other_files();
  test_sizes();
  test_global_heap();
  return check_report("test_h5read");
}
