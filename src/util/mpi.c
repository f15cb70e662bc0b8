/*
** util/mpi.h: the few MPI calls rodlab makes, or their one-process stand-ins
** when it is built without MPI.
*/
#include "util/mpi.h"

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The gather of one process: its own bytes. */
static int gather_one(const char *buf, size_t len, char **all, size_t *lens, rl_err *err) {
  *all = malloc(len + 1);
  if (!*all) return rl_err_set(err, RL_ENOMEM, "no memory for %zu bytes", len);
  memcpy(*all, buf, len);
  lens[0] = len;
  return RL_OK;
}

#ifdef RL_HAVE_MPI
#include <mpi.h>

static int started; /* by rl_mpi_init */

int rl_mpi_built(void) { return 1; }

/* Started by a launcher: the variables Open MPI, PMIx, MPICH and Slurm's
   srun give every rank. */
static int launched(void) {
  static const char *const vars[] = {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK",
                                     "PMI_SIZE"};
  for (size_t i = 0; i < sizeof vars / sizeof *vars; i++)
    if (getenv(vars[i])) return 1;
  return 0;
}

int rl_mpi_init(int *argc, char ***argv, rl_err *err) {
  if (!launched()) return RL_OK;
  int provided;
  if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
    return rl_err_set(err, RL_EIO, "MPI_Init_thread failed");
  started = 1;
  if (provided < MPI_THREAD_FUNNELED)
    return rl_err_set(err, RL_EINVAL, "this MPI gives no MPI_THREAD_FUNNELED, which the thread "
                      "pools need");
  return RL_OK;
}

void rl_mpi_finalize(int status) {
  if (!started) return;
  if (status != 0 && rl_mpi_size() > 1) MPI_Abort(MPI_COMM_WORLD, status);
  MPI_Finalize();
}

int rl_mpi_started(void) { return started; }

int rl_mpi_rank(void) {
  int r = 0;
  if (started) MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int rl_mpi_size(void) {
  int n = 1;
  if (started) MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

/* A count MPI takes (an int), or an error. */
static int count(size_t n, int *c, rl_err *err) {
  if (n > INT_MAX) return rl_err_set(err, RL_EINVAL, "%zu items in one MPI message", n);
  *c = (int)n;
  return RL_OK;
}

static int mpi_fail(int rc, const char *what, rl_err *err) {
  char msg[MPI_MAX_ERROR_STRING];
  int len = 0;
  MPI_Error_string(rc, msg, &len);
  return rl_err_set(err, RL_EIO, "%s failed: %.*s", what, len, msg);
}

int rl_mpi_send(const double *buf, size_t n, int peer, rl_err *err) {
  int c = 0, rc = count(n, &c, err);
  if (rc) return rc;
  rc = MPI_Send(buf, c, MPI_DOUBLE, peer, 0, MPI_COMM_WORLD);
  return rc == MPI_SUCCESS ? RL_OK : mpi_fail(rc, "MPI_Send", err);
}

int rl_mpi_recv(double *buf, size_t n, int peer, rl_err *err) {
  int c = 0, rc = count(n, &c, err);
  if (rc) return rc;
  rc = MPI_Recv(buf, c, MPI_DOUBLE, peer, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return rc == MPI_SUCCESS ? RL_OK : mpi_fail(rc, "MPI_Recv", err);
}

int rl_mpi_allgatherv(double *buf, const int *counts, const int *displs, rl_err *err) {
  int rc = MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, buf, counts, displs, MPI_DOUBLE,
                          MPI_COMM_WORLD);
  return rc == MPI_SUCCESS ? RL_OK : mpi_fail(rc, "MPI_Allgatherv", err);
}

int rl_mpi_gather(const char *buf, size_t len, char **all, size_t *lens, rl_err *err) {
  if (!started) return gather_one(buf, len, all, lens, err);
  const int size = rl_mpi_size(), root = rl_mpi_rank() == 0;
  int c = 0, rc = count(len, &c, err);
  *all = NULL;
  if (rc) return rc;
  int *counts = NULL, *displs = NULL;
  if (root) {
    counts = malloc(2 * (size_t)size * sizeof *counts);
    if (!counts) return rl_err_set(err, RL_ENOMEM, "no memory for a gather of %d ranks", size);
    displs = counts + size;
  }
  rc = MPI_Gather(&c, 1, MPI_INT, counts, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (rc != MPI_SUCCESS) {
    free(counts);
    return mpi_fail(rc, "MPI_Gather", err);
  }
  char *out = NULL;
  if (root) {
    size_t total = 0;
    for (int r = 0; r < size; r++) {
      displs[r] = total <= INT_MAX ? (int)total : 0;
      total += (size_t)counts[r];
      lens[r] = (size_t)counts[r];
    }
    /* the senders wait in MPI_Gatherv: a root that cannot take their
       bytes must end the job, not return */
    if (total > INT_MAX) {
      fprintf(stderr, "rodlab: %zu bytes gathered on rank 0, more than MPI can\n", total);
      MPI_Abort(MPI_COMM_WORLD, 1);
    }
    if (!(out = malloc(total + 1))) {
      fprintf(stderr, "rodlab: no memory on rank 0 for %zu gathered bytes\n", total);
      MPI_Abort(MPI_COMM_WORLD, 1);
    }
  }
  rc = MPI_Gatherv(buf, c, MPI_CHAR, out, counts, displs, MPI_CHAR, 0, MPI_COMM_WORLD);
  free(counts);
  if (rc != MPI_SUCCESS) {
    free(out);
    return mpi_fail(rc, "MPI_Gatherv", err);
  }
  *all = out;
  return RL_OK;
}

#else /* one process */

int rl_mpi_built(void) { return 0; }
int rl_mpi_init(int *argc, char ***argv, rl_err *err) { return RL_OK; }
void rl_mpi_finalize(int status) {}
int rl_mpi_started(void) { return 0; }
int rl_mpi_rank(void) { return 0; }
int rl_mpi_size(void) { return 1; }

/* With one rank there is no peer: an exchange is a caller's mistake. */
static int no_peer(rl_err *err) {
  return rl_err_set(err, RL_EINVAL, "no MPI: this rodlab was built without -DRL_MPI=ON");
}

int rl_mpi_send(const double *buf, size_t n, int peer, rl_err *err) { return no_peer(err); }
int rl_mpi_recv(double *buf, size_t n, int peer, rl_err *err) { return no_peer(err); }
int rl_mpi_allgatherv(double *buf, const int *counts, const int *displs, rl_err *err) {
  return RL_OK; /* one rank holds everything already */
}

int rl_mpi_gather(const char *buf, size_t len, char **all, size_t *lens, rl_err *err) {
  return gather_one(buf, len, all, lens, err);
}

#endif
