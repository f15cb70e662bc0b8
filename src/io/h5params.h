/*
** What ran, as the writer records it (internal to src/io): the sim's
** settings, each run's, each rod's parameters and their log, the clamps;
** and the list of what differs between a file and a sim.
*/
#ifndef RL_H5PARAMS_H
#define RL_H5PARAMS_H

#include "io/h5out.h"
#include "io/h5series.h"

/* The parameters of a rod that a run may change, as logged. */
typedef struct rod_params {
  rl_moduli mod;
  int kind;          /* rl_omega_kind */
  double omega[3];   /* RL_OMEGA_CONST, else NaN */
  double wave[4];    /* kappa1, kappa2, tau, sigma for RL_OMEGA_WAVE, else NaN */
  size_t ntethers;
  rl_tether *tethers;
} rod_params;

void h5_params_free(rod_params *p);
int h5_params_of(const rl_rod *rod, rod_params *p);
/* Bit for bit (NaN marks what does not apply); a Lua Omega by its kind only. */
int h5_params_equal(const rod_params *a, const rod_params *b);

/* /rodK/changes: one row per change; tether rows concatenated. */
enum { CH_STEP, CH_MODULI, CH_KIND, CH_OMEGA, CH_WAVE, CH_NTETHERS, CH_NODE, CH_STIFFNESS,
       CH_ANCHOR, NCH };

/* A rod's log as a writer holds it. */
typedef struct h5_log {
  hid_t ch[NCH];
  long changes, tether_rows; /* rows committed */
  rod_params last;           /* the parameters of the last row */
} h5_log;

int h5_changes_create(hid_t rod_group, h5_log *r);
int h5_changes_open(hid_t rod_group, hid_t ch[NCH]);
/* One row: p in force from `step` on, committed on /step (flushed if live). */
int h5_changes_write(hid_t file, int live, h5_log *r, const rod_params *p, long long step);
/* Read row `row` into p (tether rows from t0). */
int h5_changes_read(const hid_t ch[NCH], long row, long t0, rod_params *p);
/* The committed rows in *rows; the last row with step <= step (row 0 if
   none) in *row, the tether rows before it in *t0. */
int h5_changes_scan(const hid_t ch[NCH], long long step, long *rows, long *row, long *t0);

/* The root's attributes of a new file for sim and meta. */
int h5_write_sim_attrs(hid_t file, rl_sim *sim, const rl_h5_meta *meta);
/* /runs/K (and /runs/K/params) for the run opening the file: its id, or -1. */
hid_t h5_write_run(hid_t file, long k, rl_sim *sim, const rl_h5_meta *meta, rl_h5_mode mode,
                   long first_record);
int h5_write_rod_attrs(hid_t g, const rl_rod *rod, rl_units u);
/* The attributes of /reactions: each of the K clamps' rod, node, motor, axis. */
int h5_reaction_attrs(hid_t g, rl_sim *sim, size_t K);

/*
** What differs between the file and the sim in what makes the file's
** identity: the rod count, every file-scope setting of the parameter tables
** (step/params.h), each rod's n and ds, the clamps (count, rod, node),
** /work, and (record >= 0) the record flags' datasets. Appended to buf; -1
** if the file is not a rodlab output file (no nrods). Append and restore
** both refuse on it, so they refuse the same.
*/
int h5_identity_differ(hid_t file, rl_sim *sim, int record, char *buf, size_t len);

/* Appends "; " and the formatted text to the list of differences buf. */
void h5_differ(char *buf, size_t len, const char *fmt, ...) RL_PRINTF(3, 4);
/* What differs between rod i's parameters a in the file (from step `from`)
   and b in the sim. */
void h5_params_differ(char *buf, size_t len, size_t i, const rod_params *a, const rod_params *b,
                      long long from);

#endif
