/*
** HDF5 output of a run (layout and guarantees in docs/output.md): one file
** per run, or several runs continued in one file; chunked extendible
** datasets appended at each output step in an order that leaves every
** record below the length of /time complete, whenever the writer dies.
** The file is written in HDF5's single-writer/multiple-reader mode (SWMR),
** under a lock of rodlab's own that keeps a second writer out.
*/
#ifndef RL_H5OUT_H
#define RL_H5OUT_H

#include <stddef.h>

#include "step/run.h"
#include "step/sim.h"

typedef struct rl_h5 rl_h5;

/* A script parameter (rodlab.arg) with the value the script got. */
enum { RL_PARAM_NUMBER, RL_PARAM_INTEGER, RL_PARAM_STRING, RL_PARAM_BOOLEAN };
typedef struct rl_h5_param {
  const char *name;
  int type;          /* RL_PARAM_* */
  double number;     /* RL_PARAM_NUMBER */
  long long integer; /* RL_PARAM_INTEGER; 0 or 1 for RL_PARAM_BOOLEAN */
  const char *string; /* RL_PARAM_STRING */
} rl_h5_param;

/* What ran: written as attributes (docs/output.md). Every field may be 0. */
typedef struct rl_h5_meta {
  const char *scenario_path;
  const char *scenario_source; /* full text of the script */
  const char *command_line;
  size_t nparams;
  const rl_h5_param *params;
  const rl_run_opts *run;      /* the run's settings */
  const char *stop_label;      /* what the stop function is, for a run with one */
  unsigned record;             /* more in every record: RL_H5_PARTS | RL_H5_FORCES */
} rl_h5_meta;

/* What meta->record adds to every record: RL_H5_PARTS the velocity parts of
   rl_sim_velocity_parts and the angular velocities, RL_H5_FORCES each node's
   force and torque and /power (docs/output.md). A continued file must be
   asked for what it holds. */
enum { RL_H5_PARTS = 1, RL_H5_FORCES = 2 };

/* A new file (refused if the file or its .xdmf exists), a replaced one, or
   one continued (created if missing). */
typedef enum rl_h5_mode { RL_H5_NEW, RL_H5_OVERWRITE, RL_H5_APPEND } rl_h5_mode;

/*
** Open path for a run of sim: lock it (refused, naming the other writer's
** pid, if another run holds it), then write the parameters (sim, every rod:
** n, ds, moduli, Omega, tethers), the metadata and the run's settings. A new
** file is built beside path (path.part) and renamed into place, so that a
** run killed meanwhile leaves no broken file. RL_H5_APPEND checks that the
** file was written for the same rods and that the sim is at or past its last
** record (at it: in the same state, bit for bit, as after sim:restore);
** it refuses what rl_h5_restore refuses, and a `record` other than the
** file's (docs/output.md, "Continuing a file"). RL_H5_OVERWRITE replaces
** only a regular file rodlab wrote. NULL on failure, with a message in err.
*/
rl_h5 *rl_h5_create(const char *path, rl_h5_mode mode, rl_sim *sim,
                    const rl_h5_meta *meta, rl_err *err);
/* Append the sim's current state as one record and flush it: RL_OK or an
   rl_err code (also with err NULL). After a failed write every further
   append fails. */
int rl_h5_append(rl_h5 *h, rl_sim *sim, rl_err *err);
/* Log each rod whose parameters (moduli, Omega, tethers) changed since the
   last call, with the sim's step count: they are in force from that step.
   rl_h5_append calls it; call it also where a run's callback may change a
   rod (the Lua stop function), to get the exact step. */
int rl_h5_note_changes(rl_h5 *h, rl_sim *sim, rl_err *err);
long rl_h5_records(const rl_h5 *h);
/* The run's step count when it stopped, if past the last record; written at
   close as the attribute final_step (default: the step of the last record). */
void rl_h5_set_final_step(rl_h5 *h, long steps);
/*
** Record why the run stopped, close the file, write the ParaView XDMF
** sidecar (path with .xdmf) and release the lock; h may be NULL. A sidecar
** that cannot be written is a warning on stderr, not a failure. After a
** failed write the file is closed without touching its attributes.
*/
int rl_h5_close(rl_h5 *h, const char *stop_reason, rl_err *err);

/* The sink of a run (step/run.h) writing to h: a record is rl_h5_append,
   the finish records the final step and closes h, which is then freed. */
rl_sink rl_h5_sink(rl_h5 *h);
/* The sink of a run that writes nothing but makes every flow evaluation a
   record of rl_h5_append with these record flags (meta->record) makes: for
   the ranks of a distributed sim (kernel/stokes_dist.h) other than the one
   writing, whose evaluations are collective. *record must outlive the run. */
rl_sink rl_h5_follower_sink(const unsigned *record);

/*
** Put sim in the state of record `record` (0-based; -1: the last) of an
** output file: every rod's positions and frames, the step count and time.
** The sim must be the one the file was written for (rods, n, ds, the
** file-scope settings of step/params.h, clamps, /work) with the moduli,
** Omega and tethers in force at the record: RL_EINVAL listing every
** difference otherwise; a dataset of another shape or storage, a link out
** of the file, or a non-finite or non-orthonormal state is RL_EIO naming
** it. Nothing is changed then. *restored
** (may be NULL) is the record restored, from 1; for record -1 of a file
** with no complete record (killed before its first), 0: nothing changes,
** so the run starts afresh.
*/
int rl_h5_restore(rl_sim *sim, const char *path, long record, long *restored, rl_err *err);

#endif
