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

static void xdmf_rod(FILE *f, const h5_xdmf *h, const char *file, size_t i, long rec) {
  const unsigned long long n = h->n[i], R = (unsigned long long)h->records,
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
               "Center=\"Grid\">\n", h5_energy_names[c]);
    snprintf(dset, sizeof dset, "/rod%zu/energy/%s", i + 1, h5_energy_names[c]);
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
