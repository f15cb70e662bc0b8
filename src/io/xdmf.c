/*
** The ParaView sidecar (xdmf.h): every record a spatial collection of the
** rods as polylines, in a temporal collection; the data stay in the .h5.
*/
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "io/h5lock.h"
#include "io/h5out.h"
#include "io/h5series.h"
#include "io/xdmf.h"

char *h5_xdmf_path(const char *path) {
  size_t len = strlen(path);
  if (len >= 3 && strcmp(path + len - 3, ".h5") == 0) len -= 3;
  return h5_with_suffix(path, len, ".xdmf");
}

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

/* What one slab of a rod's dataset is: a node vector [R][n][3], row j of
   the node frames [R][n][3][3], or column j of the segments' [R][n-1][4]. */
enum { SLAB_VECTOR, SLAB_FRAME_ROW, SLAB_SEGMENT_COLUMN };

static void rod_slab(FILE *f, const h5_xdmf *h, const char *file, size_t i, long rec,
                     const char *name, int kind, unsigned long long j) {
  const unsigned long long n = h->n[i], R = (unsigned long long)h->records,
                           r = (unsigned long long)rec;
  char dset[80], dims[32];
  snprintf(dset, sizeof dset, "/rod%zu/%s", i + 1, name);
  if (kind == SLAB_FRAME_ROW) {
    const unsigned long long s[4] = {r, 0, j, 0}, c[4] = {1, n, 1, 3}, d[4] = {R, n, 3, 3};
    snprintf(dims, sizeof dims, "%llu 3", n);
    xdmf_slab(f, "            ", file, dset, dims, 4, s, c, d);
  } else if (kind == SLAB_SEGMENT_COLUMN) {
    const unsigned long long s[3] = {r, 0, j}, c[3] = {1, n - 1, 1}, d[3] = {R, n - 1, 4};
    snprintf(dims, sizeof dims, "%llu", n - 1);
    xdmf_slab(f, "            ", file, dset, dims, 3, s, c, d);
  } else {
    const unsigned long long s[3] = {r, 0, 0}, c[3] = {1, n, 3}, d[3] = {R, n, 3};
    snprintf(dims, sizeof dims, "%llu 3", n);
    xdmf_slab(f, "            ", file, dset, dims, 3, s, c, d);
  }
}

static void attribute(FILE *f, const char *name, const char *unit, const char *type,
                      const char *center) {
  fputs("          <Attribute Name=\"", f);
  xml_escaped(f, name);
  if (unit) {
    fputs(" (", f);
    xml_escaped(f, unit);
    fputc(')', f);
  }
  fprintf(f, "\" AttributeType=\"%s\" Center=\"%s\">\n", type, center);
}

/*
** What never changes, the rod's segments as 2-node polylines (cells, so
** that segment energies are cell arrays) and the rod number at each node:
** written in the first record and included by the others (XInclude of the
** first record's elements, the only sharing ParaView's default reader
** follows): children 1 and 3 of the rod's Grid there.
*/
static void fixed_part(FILE *f, const h5_xdmf *h, size_t i, long rec, int child) {
  const unsigned long long n = h->n[i];
  if (rec > 0) {
    fprintf(f, "          <xi:include xpointer=\"element(/1/1/1/1/%zu/%d)\"/>\n", i + 2, child);
  } else if (child == 1) {
    fprintf(f, "          <Topology TopologyType=\"Polyline\" NumberOfElements=\"%llu\" "
               "NodesPerElement=\"2\">\n            <DataItem Dimensions=\"%llu 2\" "
               "NumberType=\"Int\" Format=\"XML\">", n - 1, n - 1);
    for (unsigned long long k = 0; k + 1 < n; k++) fprintf(f, k ? " %llu %llu" : "%llu %llu", k, k + 1);
    fputs("</DataItem>\n          </Topology>\n", f);
  } else {
    attribute(f, "rod", NULL, "Scalar", "Node");
    fprintf(f, "            <DataItem Dimensions=\"%llu\" NumberType=\"Int\" Format=\"XML\">", n);
    for (unsigned long long k = 0; k < n; k++) fprintf(f, k ? " %zu" : "%zu", i + 1);
    fputs("</DataItem>\n          </Attribute>\n", f);
  }
}

/* Rod i in record rec: a grid of its own, with every array the file has. */
static void xdmf_rod(FILE *f, const h5_xdmf *h, const char *file, size_t i, long rec) {
  static const char *const segment_energy[4] = {"bend energy", "twist energy", "shear energy",
                                                "stretch energy"};
  /* node vectors: the velocity, the frame's directors, what `record` adds */
  static const struct {
    const char *name, *dset;
    int kind, row;
    rl_quantity q;
    unsigned needs;
  } vec[] = {
    {"velocity", "velocities", SLAB_VECTOR, 0, RL_Q_VELOCITY, 0},
    {"D1", "frames", SLAB_FRAME_ROW, 0, RL_Q_ONE, 0},
    {"D2", "frames", SLAB_FRAME_ROW, 1, RL_Q_ONE, 0},
    {"D3", "frames", SLAB_FRAME_ROW, 2, RL_Q_ONE, 0},
    {"angular velocity", "angular_velocities", SLAB_VECTOR, 0, RL_Q_ANGULAR_VELOCITY,
     RL_H5_PARTS},
    {"force", "forces", SLAB_VECTOR, 0, RL_Q_FORCE, RL_H5_FORCES},
    {"torque", "torques", SLAB_VECTOR, 0, RL_Q_TORQUE, RL_H5_FORCES},
  };
  const char *energy = rl_units_label(h->units, RL_Q_ENERGY);
  fprintf(f, "        <Grid Name=\"rod%zu\" GridType=\"Uniform\">\n", i + 1);
  fixed_part(f, h, i, rec, 1);
  fputs("          <Geometry GeometryType=\"XYZ\">\n", f);
  rod_slab(f, h, file, i, rec, "positions", SLAB_VECTOR, 0);
  fputs("          </Geometry>\n", f);
  fixed_part(f, h, i, rec, 3);
  for (size_t v = 0; v < sizeof vec / sizeof vec[0]; v++) {
    if (vec[v].needs && !(h->record & vec[v].needs)) continue;
    attribute(f, vec[v].name, vec[v].q == RL_Q_ONE ? NULL : rl_units_label(h->units, vec[v].q),
              "Vector", "Node");
    rod_slab(f, h, file, i, rec, vec[v].dset, vec[v].kind, (unsigned long long)vec[v].row);
    fputs("          </Attribute>\n", f);
  }
  for (int c = 0; c < 4; c++) { /* each segment's, a cell array */
    attribute(f, segment_energy[c], energy, "Scalar", "Cell");
    rod_slab(f, h, file, i, rec, "segment_energy", SLAB_SEGMENT_COLUMN, (unsigned long long)c);
    fputs("          </Attribute>\n", f);
  }
  for (int c = 0; c < NCOMP; c++) { /* the rod's, field data */
    char name[64], dset[64];
    snprintf(name, sizeof name, "%s energy", h5_energy_names[c]);
    snprintf(dset, sizeof dset, "/rod%zu/energy/%s", i + 1, h5_energy_names[c]);
    attribute(f, name, energy, "Scalar", "Grid");
    const unsigned long long s1[1] = {(unsigned long long)rec}, c1[1] = {1},
                             d1[1] = {(unsigned long long)h->records};
    xdmf_slab(f, "            ", file, dset, "1", 1, s1, c1, d1);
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
int h5_xdmf_write(const h5_xdmf *h, rl_err *err) {
  char *xpath = h5_xdmf_path(h->path);
  char *tmp = xpath ? h5_with_suffix(xpath, strlen(xpath), ".part") : NULL;
  /* never through a symbolic link planted at the temporary name */
  int fd = tmp ? open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW | O_CLOEXEC, 0666) : -1;
  FILE *f = fd >= 0 ? fdopen(fd, "w") : NULL;
  if (fd >= 0 && !f) close(fd);
  if (!f) {
    rl_err_set(err, RL_EIO, "cannot write the ParaView file of '%s': %s", h->path,
               tmp ? strerror(errno) : "no memory");
    free(tmp);
    free(xpath);
    return RL_EIO;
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
  return bad ? RL_EIO : RL_OK;
}
