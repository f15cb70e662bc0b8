/*
** The MPI rodlab uses, when it is built with it (-DRL_MPI=ON) and started
** by an MPI launcher (mpirun, mpiexec, srun); otherwise one process, rank 0
** of 1, and none of the exchanges is ever called. Only the thread that
** called rl_mpi_init calls MPI (the thread pools never do).
*/
#ifndef RL_MPI_H
#define RL_MPI_H

#include <stddef.h>

#include "util/err.h"

/* 1 if this rodlab was built with MPI. */
int rl_mpi_built(void);
/* MPI_Init_thread (funneled) if the environment shows an MPI launcher
   (OMPI_COMM_WORLD_SIZE, PMIX_RANK, PMI_RANK or PMI_SIZE), else nothing. */
int rl_mpi_init(int *argc, char ***argv, rl_err *err);
/* After the program's work: MPI_Finalize, or, when status is not 0 on
   several ranks, MPI_Abort(status), so that no rank waits for ever for one
   that failed. Nothing if MPI was not started. */
void rl_mpi_finalize(int status);
/* Whether rl_mpi_init started MPI (also with one rank). */
int rl_mpi_started(void);
int rl_mpi_rank(void);
int rl_mpi_size(void);

/* Blocking point-to-point exchange of n doubles with rank peer. */
int rl_mpi_send(const double *buf, size_t n, int peer, rl_err *err);
int rl_mpi_recv(double *buf, size_t n, int peer, rl_err *err);
/* In place: rank r contributes counts[r] doubles at buf + displs[r], and
   every rank receives all of them. */
int rl_mpi_allgatherv(double *buf, const int *counts, const int *displs, rl_err *err);
/* Each rank's len bytes to rank 0: there *all is one malloc'd buffer of
   the ranks' bytes in rank order, lens[r] (rl_mpi_size entries, the
   caller's) each one's length; elsewhere *all is NULL. */
int rl_mpi_gather(const char *buf, size_t len, char **all, size_t *lens, rl_err *err);

#endif
