/*
** Restarts and the parameter log: a run continued from a record of its file
** (closed, or killed with SIGKILL) with rl_h5_restore and RL_H5_APPEND is
** bit for bit the uninterrupted run, for a time-dependent Omega and a
** tether; changes made by a stop callback and between runs are logged with
** their step; mismatched sims are refused with what differs, unchanged.
*/
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <hdf5.h>

#include "check.h"
#include "io/h5out.h"
#include "io/h5read.h"
#include "rod/rod.h"
#include "step/run.h"
#include "step/sim.h"

#define N 12
#define DT 1e-7
#define EVERY 5
#define END 40 /* steps of the whole run */

/* A time-dependent Omega: the run's state depends on t, not only on X. */
static int omega_t(void *ctx, size_t n, const double *s, double t, double *om, rl_err *err) {
  for (size_t k = 0; k < n; k++) {
    om[3 * k] = 1.5 * cos(2e5 * t + s[k]);
    om[3 * k + 1] = 0.5 * sin(2e5 * t);
    om[3 * k + 2] = 0.3;
  }
  return RL_OK;
}

typedef struct run {
  rl_rod *rod;
  rl_sim *sim;
} run;

/* The same rod and sim each time, as a script builds them. */
static void run_new(run *r, size_t n, double dt) {
  const double anchor[3] = {0.05, 0, 0};
  r->rod = rl_rod_new_straight(n, 0.1, 0.01, NULL);
  rl_rod_set_omega_fn(r->rod, omega_t, NULL);
  rl_rod_add_tether(r->rod, 0, 0.5, anchor, NULL);
  const rl_sim_params p = {8.9e-8, 0.5, dt};
  r->sim = rl_sim_new(&p, &r->rod, 1, NULL);
  rl_sim_set_threads(r->sim, 1, NULL);
}

static void run_free(run *r) {
  rl_sim_free(r->sim);
  rl_rod_free(r->rod);
}

/* Run the sim to absolute step `to` (t_end), writing path with mode. */
static int run_to(run *r, const char *path, rl_h5_mode mode, long to, rl_stop_fn stop,
                  rl_err *err) {
  rl_h5 *h = rl_h5_create(path, mode, r->sim, NULL, err);
  if (!h) return err->code;
  rl_sink sink = rl_h5_sink(h);
  rl_run_opts o;
  rl_run_opts_init(&o);
  o.t_end = (double)to * DT;
  o.sink = &sink;
  o.every = EVERY;
  o.stop = stop;
  return rl_run(r->sim, &o, NULL, err);
}

static double *read_all(const char *path, const char *name, size_t *count) {
  rl_err err;
  rl_h5file *f = rl_h5file_open(path, &err);
  int rank;
  size_t dims[RL_H5_MAXRANK];
  *count = 1;
  double *v = NULL;
  if (f && rl_h5file_dims(f, name, &rank, dims, &err) == 0) {
    for (int i = 0; i < rank; i++) *count *= dims[i];
    v = malloc(*count * sizeof *v + 1);
    if (rl_h5file_read(f, name, v, *count, &err) < 0) {
      free(v);
      v = NULL;
    }
  }
  CHECK(v != NULL, "cannot read %s of %s: %s", name, path, err.msg);
  rl_h5file_close(f);
  return v;
}

/* Every record dataset of a and b holds the same bits. */
static void check_same_files(const char *a, const char *b) {
  static const char *const names[] = {
    "/time", "/step", "/energy/total", "/energy/tether", "/rod1/positions", "/rod1/frames",
    "/rod1/velocities", "/rod1/segment_energy", "/rod1/energy/bend", "/rod1/energy/tether"};
  for (size_t i = 0; i < sizeof names / sizeof *names; i++) {
    size_t na, nb;
    double *x = read_all(a, names[i], &na), *y = read_all(b, names[i], &nb);
    CHECK(x && y && na == nb && memcmp(x, y, na * sizeof *x) == 0,
          "%s differs between %s and %s (%zu and %zu values)", names[i], a, b, na, nb);
    free(x);
    free(y);
  }
}

/* A stop callback that kills its process at step 17 (after the record at 15). */
static int kill_at_17(void *ctx, rl_sim *sim, int *stop, rl_err *err) {
  if (rl_sim_steps(sim) == 17) raise(SIGKILL);
  *stop = 0;
  return RL_OK;
}

static void test_continue(void) {
  rl_err err;
  const char *whole = "test_restart_whole.h5", *parts = "test_restart_parts.h5",
             *killed = "test_restart_killed.h5";
  run a;
  run_new(&a, N, DT);
  CHECK(run_to(&a, whole, RL_H5_OVERWRITE, END, NULL, &err) == RL_OK, "%s", err.msg);

  /* closed at step 20, continued in a new sim */
  run b;
  run_new(&b, N, DT);
  CHECK(run_to(&b, parts, RL_H5_OVERWRITE, 20, NULL, &err) == RL_OK, "%s", err.msg);
  run_free(&b);
  run_new(&b, N, DT);
  CHECK(rl_h5_restore(b.sim, parts, -1, NULL, &err) == RL_OK, "%s", err.msg);
  CHECK(rl_sim_steps(b.sim) == 20 && rl_sim_time(b.sim) == 20 * DT, "restored step %ld",
        rl_sim_steps(b.sim));
  CHECK(run_to(&b, parts, RL_H5_APPEND, END, NULL, &err) == RL_OK, "%s", err.msg);
  check_same_files(whole, parts);
  CHECK(memcmp(rl_rod_positions(a.rod), rl_rod_positions(b.rod), 3 * N * sizeof(double)) == 0 &&
        memcmp(rl_rod_frames(a.rod), rl_rod_frames(b.rod), 9 * N * sizeof(double)) == 0,
        "the continued run ends in the uninterrupted run's state");
  run_free(&b);

  /* killed at step 17: continued from its last record (step 15) */
  remove(killed);
  remove("test_restart_killed.xdmf");
  fflush(NULL);
  pid_t pid = fork();
  if (pid == 0) {
    run k;
    run_new(&k, N, DT);
    run_to(&k, killed, RL_H5_NEW, END, kill_at_17, &err);
    _exit(3);
  }
  int status;
  CHECK(waitpid(pid, &status, 0) == pid && WIFSIGNALED(status), "the writer was killed");
  run_new(&b, N, DT);
  CHECK(rl_h5_restore(b.sim, killed, -1, NULL, &err) == RL_OK, "%s", err.msg);
  CHECK(rl_sim_steps(b.sim) == 15, "restored the killed run's step 15, got %ld",
        rl_sim_steps(b.sim));
  CHECK(run_to(&b, killed, RL_H5_APPEND, END, NULL, &err) == RL_OK, "%s", err.msg);
  check_same_files(whole, killed);
  run_free(&b);

  /* from a middle record (4: step 15) without output, to the same end */
  run_new(&b, N, DT);
  CHECK(rl_h5_restore(b.sim, whole, 3, NULL, &err) == RL_OK && rl_sim_steps(b.sim) == 15,
        "restore record 4: %s", err.msg);
  CHECK(rl_sim_step(b.sim, END - 15, &err) == RL_OK, "%s", err.msg);
  CHECK(memcmp(rl_rod_positions(a.rod), rl_rod_positions(b.rod), 3 * N * sizeof(double)) == 0,
        "stepping on from record 4 ends in the same state");
  run_free(&b);

  rl_h5file *f = rl_h5file_open(killed, &err);
  size_t nruns = 0;
  CHECK(f && rl_h5file_nmembers(f, "/runs", &nruns, &err) == 0 && nruns == 2,
        "the killed file has 2 runs: %zu", nruns);
  double v = 0;
  CHECK(f && rl_h5file_attr_numbers(f, "/runs/2", "start_step", &v, 1, &err) == 0 && v == 15,
        "run 2 starts at step 15");
  CHECK(f && rl_h5file_attr_numbers(f, "/runs/2", "first_record", &v, 1, &err) == 0 && v == 4,
        "run 2's first record is the file's 4th (the restored state)");
  rl_h5file_close(f);

  /* past the file's last record: the records go on from there */
  const char *past = "test_restart_past.h5";
  run_new(&b, N, DT);
  CHECK(run_to(&b, past, RL_H5_OVERWRITE, 10, NULL, &err) == RL_OK, "%s", err.msg);
  CHECK(rl_sim_step(b.sim, 3, &err) == RL_OK, "%s", err.msg);
  CHECK(run_to(&b, past, RL_H5_APPEND, 20, NULL, &err) == RL_OK, "append past the end: %s",
        err.msg);
  size_t ns;
  double *st = read_all(past, "/step", &ns);
  CHECK(st && ns == 6 && st[2] == 10 && st[3] == 13 && st[4] == 15 && st[5] == 20,
        "records at 0, 5, 10, then 13, 15, 20");
  free(st);
  run_free(&b);

  /* refusals: behind the file, or not in its last state */
  run_new(&b, N, DT);
  rl_h5 *h = rl_h5_create(whole, RL_H5_APPEND, b.sim, NULL, &err);
  CHECK(h == NULL && strstr(err.msg, "ends at step 40") && strstr(err.msg, "sim:restore"),
        "a sim behind the file: %s", err.msg);
  CHECK(rl_h5_restore(b.sim, whole, -1, NULL, &err) == RL_OK, "%s", err.msg);
  rl_rod_positions_mut(b.rod)[4] += 1e-9;
  h = rl_h5_create(whole, RL_H5_APPEND, b.sim, NULL, &err);
  CHECK(h == NULL && strstr(err.msg, "not in the state of the last record"),
        "a sim in another state: %s", err.msg);
  run_free(&b);
  run_free(&a);
}

static void test_restore_refusals(void) {
  rl_err err;
  const char *whole = "test_restart_whole.h5";
  run b;
  run_new(&b, N + 1, DT);
  CHECK(rl_h5_restore(b.sim, whole, -1, NULL, &err) == RL_EINVAL &&
        strstr(err.msg, "rod 1: n = 12, ds = 0.10000000000000001 in the file; n = 13"),
        "n: %s", err.msg);
  run_free(&b);
  run_new(&b, N, 2 * DT);
  CHECK(rl_h5_restore(b.sim, whole, -1, NULL, &err) == RL_EINVAL &&
        strstr(err.msg, "dt = 9.9999999999999995e-08 in the file, 1.9999999999999999e-07"),
        "dt: %s", err.msg);
  run_free(&b);
  run_new(&b, N, DT);
  rl_moduli m = rl_rod_moduli(b.rod);
  m.a[0] *= 2;
  rl_rod_set_moduli(b.rod, &m, NULL);
  const double anchor[3] = {1, 2, 3};
  rl_rod_add_tether(b.rod, 3, 1.0, anchor, NULL);
  const double x0 = rl_rod_positions(b.rod)[5];
  CHECK(rl_h5_restore(b.sim, whole, 2, NULL, &err) == RL_EINVAL &&
        strstr(err.msg, "cannot restore record 3 of 'test_restart_whole.h5'") &&
        strstr(err.msg, "rod 1: a1 = 0.0035000000000000001 in the file (from step 0), "
                        "0.0070000000000000001 in the sim") &&
        strstr(err.msg, "1 tether(s) in the file (from step 0), 2 in the sim"),
        "moduli and tethers: %s", err.msg);
  CHECK(rl_sim_steps(b.sim) == 0 && rl_rod_positions(b.rod)[5] == x0,
        "a refused restore changes nothing");
  CHECK(rl_h5_restore(b.sim, whole, 9, NULL, &err) == RL_EINVAL && strstr(err.msg, "records 1..9"),
        "record out of range: %s", err.msg);
  CHECK(rl_h5_restore(b.sim, "test_restart_none.h5", -1, NULL, &err) != RL_OK &&
        strstr(err.msg, "test_restart_none.h5"), "missing file: %s", err.msg);
  run_free(&b);
}

/* Changes the rod's parameters at steps 7, 12 and 14 of the run. */
static int change_params(void *ctx, rl_sim *sim, int *stop, rl_err *err) {
  rl_rod *rod = rl_sim_rod(sim, 0);
  const long s = rl_sim_steps(sim);
  if (s == 7) {
    rl_moduli m = rl_rod_moduli(rod);
    m.a[0] = 5e-3;
    rl_rod_set_moduli(rod, &m, NULL);
  } else if (s == 12) {
    const double anchor[3] = {0, 0.2, 0.3};
    rl_rod_add_tether(rod, N - 1, 0.25, anchor, NULL);
  } else if (s == 14) {
    const double om[3] = {1, 0, 0.5};
    rl_rod_set_omega_const(rod, om, NULL);
  }
  *stop = 0;
  return rl_h5_note_changes(ctx, sim, err) ? RL_EIO : RL_OK;
}

static void test_changes(void) {
  const char *path = "test_restart_changes.h5";
  rl_err err;
  run r;
  run_new(&r, N, DT);
  rl_h5 *h = rl_h5_create(path, RL_H5_OVERWRITE, r.sim, NULL, &err);
  CHECK(h != NULL, "%s", err.msg);
  rl_sink sink = rl_h5_sink(h);
  rl_run_opts o;
  rl_run_opts_init(&o);
  o.steps = 20;
  o.sink = &sink;
  o.every = EVERY;
  o.stop = change_params;
  o.stop_ctx = h;
  CHECK(rl_run(r.sim, &o, NULL, &err) == RL_OK, "%s", err.msg);
  /* between two runs: b1, logged at the second run's first step */
  rl_moduli m = rl_rod_moduli(r.rod);
  m.b[0] = 0.6;
  rl_rod_set_moduli(r.rod, &m, NULL);
  CHECK(run_to(&r, path, RL_H5_APPEND, 25, NULL, &err) == RL_OK, "%s", err.msg);
  size_t n;
  double *step = read_all(path, "/rod1/changes/step", &n);
  CHECK(step && n == 5 && step[0] == 0 && step[1] == 7 && step[2] == 12 && step[3] == 14 &&
        step[4] == 20, "change steps (%zu)", n);
  double *mod = read_all(path, "/rod1/changes/moduli", &n);
  CHECK(mod && n == 30 && mod[0] == 3.5e-3 && mod[6] == 5e-3 && mod[6 + 3] == 0.8 &&
        mod[24 + 3] == 0.6 && mod[24] == 5e-3, "moduli rows");
  double *kind = read_all(path, "/rod1/changes/omega_kind", &n);
  CHECK(kind && n == 5 && kind[2] == 2 && kind[3] == 0, "Omega kinds: lua-function, then const");
  double *om = read_all(path, "/rod1/changes/omega", &n);
  CHECK(om && n == 15 && isnan(om[0]) && om[9] == 1 && om[11] == 0.5, "the const Omega row");
  double *nt = read_all(path, "/rod1/changes/ntethers", &n);
  CHECK(nt && n == 5 && nt[0] == 1 && nt[1] == 1 && nt[2] == 2 && nt[4] == 2, "tether counts");
  double *node = read_all(path, "/rod1/changes/tether_node", &n);
  CHECK(node && n == 8 && node[0] == 1 && node[2] == 1 && node[3] == N && node[4] == 1,
        "tether rows (1, 1, 2, 2, 2 per change): %zu", n);
  double *anchor = read_all(path, "/rod1/changes/tether_anchor", &n);
  CHECK(anchor && n == 24 && anchor[3 * 3 + 1] == 0.2, "tether anchors");
  free(step);
  free(mod);
  free(kind);
  free(om);
  free(nt);
  free(node);
  free(anchor);
  /* a restore past step 7 wants a1 = 5e-3 and the rest in force there */
  run b;
  run_new(&b, N, DT);
  CHECK(rl_h5_restore(b.sim, path, 2, NULL, &err) == RL_EINVAL &&
        strstr(err.msg, "a1 = 0.0050000000000000001 in the file (from step 7)"),
        "restore after a change: %s", err.msg);
  run_free(&b);
  run_free(&r);
}

/* A free straight rod in a sim of p; clamped at node `clamp` (from 1; 0: none). */
static void sim_of(run *r, const rl_sim_params *p, size_t clamp, rl_loads **loads) {
  r->rod = rl_rod_new_straight(N, 0.1, 0.01, NULL);
  r->sim = rl_sim_new(p, &r->rod, 1, NULL);
  *loads = NULL;
  if (clamp) {
    rl_clamp c;
    *loads = rl_loads_new(r->rod, NULL);
    rl_clamp_init(&c, r->rod, clamp - 1);
    rl_loads_clamp(*loads, &c, NULL);
    rl_sim_set_loads(r->sim, *loads, NULL);
  }
  CHECK(r->sim != NULL, "sim_of");
}

/* Write 10 steps to path (mode), with the record flags `record`. */
static int write_steps(run *r, const char *path, rl_h5_mode mode, unsigned record, rl_err *err) {
  rl_h5_meta meta = {0};
  meta.record = record;
  rl_h5 *h = rl_h5_create(path, mode, r->sim, &meta, err);
  if (!h) return err->code;
  rl_sink sink = rl_h5_sink(h);
  rl_run_opts o;
  rl_run_opts_init(&o);
  o.steps = 10;
  o.sink = &sink;
  o.every = 5;
  return rl_run(r->sim, &o, NULL, err);
}

/*
** A continued file must be continued by the sim it was written for: append
** and restore refuse the same differences (one check), each named, all in
** one message.
*/
static void test_identity(void) {
  const char *path = "test_restart_identity.h5";
  const rl_sim_params euler = {8.9e-8, 0.5, DT};
  rl_err err;
  run a;
  rl_loads *la, *lb;
  sim_of(&a, &euler, 0, &la);
  CHECK(write_steps(&a, path, RL_H5_OVERWRITE, 0, &err) == RL_OK, "%s", err.msg);
  static const struct {
    const char *what, *expect;
  } cases[] = {
    {"bdf", "method = \"euler\" in the file, \"bdf\" in the sim"},
    {"torque", "torque = \"thesis\" in the file, \"variational\" in the sim"},
    {"units", "units = \"thesis\" in the file, \"pN-um-s\" in the sim"},
    {"contact", "contact_distance = 0 in the file, 0.20000000000000001 in the sim"},
    {"clamp", "0 clamp(s) in the file, 1 in the sim"},
    {"record", "the file records neither parts nor forces, the run asks for { \"forces\" }"},
  };
  for (size_t c = 0; c < sizeof cases / sizeof *cases; c++) {
    rl_sim_params p = euler;
    const char *w = cases[c].what;
    if (strcmp(w, "bdf") == 0) p.method = RL_BDF, p.dt = 0;
    if (strcmp(w, "torque") == 0) p.torque = RL_TORQUE_VARIATIONAL;
    if (strcmp(w, "units") == 0) p.units = RL_UNITS_PN;
    if (strcmp(w, "contact") == 0) p.contact.distance = 0.2, p.contact.stiffness = 1;
    run b;
    sim_of(&b, &p, strcmp(w, "clamp") == 0, &lb);
    const unsigned record = strcmp(w, "record") == 0 ? RL_H5_FORCES : 0;
    rl_h5_meta meta = {0};
    meta.record = record;
    CHECK(rl_h5_create(path, RL_H5_APPEND, b.sim, &meta, &err) == NULL &&
          err.code == RL_EINVAL && strstr(err.msg, cases[c].expect),
          "append refuses %s: %s", w, err.msg);
    if (record == 0)
      CHECK(rl_h5_restore(b.sim, path, -1, NULL, &err) == RL_EINVAL &&
            strstr(err.msg, cases[c].expect), "restore refuses %s: %s", w, err.msg);
    rl_sim_free(b.sim);
    rl_loads_free(lb);
    rl_rod_free(b.rod);
  }
  /* every difference at once, in one message */
  rl_sim_params p = euler;
  p.method = RL_BDF, p.dt = 0, p.torque = RL_TORQUE_VARIATIONAL, p.units = RL_UNITS_PN;
  p.contact.distance = 0.2, p.contact.stiffness = 1;
  run b;
  sim_of(&b, &p, 2, &lb);
  CHECK(rl_h5_create(path, RL_H5_APPEND, b.sim, NULL, &err) == NULL, "append refuses all");
  char append_msg[sizeof err.msg];
  strcpy(append_msg, err.msg);
  CHECK(rl_h5_restore(b.sim, path, -1, NULL, &err) == RL_EINVAL, "restore refuses all");
  for (size_t c = 0; c + 1 < sizeof cases / sizeof *cases; c++) {
    CHECK(strstr(append_msg, cases[c].expect), "append's message names %s: %s", cases[c].what,
          append_msg);
    CHECK(strstr(err.msg, cases[c].expect), "restore's message names %s: %s", cases[c].what,
          err.msg);
  }
  CHECK(strstr(err.msg, "dt = 9.9999999999999995e-08 in the file, 0 in the sim") &&
        strstr(err.msg, "the sim has loads, clamps or contact, the file has no /work"),
        "and dt, /work: %s", err.msg);
  rl_sim_free(b.sim);
  rl_loads_free(lb);
  rl_rod_free(b.rod);

  /* a clamped file: appending without its clamps (or at other nodes) is refused */
  rl_sim_free(a.sim);
  rl_rod_free(a.rod);
  sim_of(&a, &euler, 1, &la);
  CHECK(write_steps(&a, path, RL_H5_OVERWRITE, RL_H5_PARTS, &err) == RL_OK, "%s", err.msg);
  sim_of(&b, &euler, 3, &lb);
  {
    rl_h5_meta meta = {0};
    meta.record = RL_H5_PARTS;
    CHECK(rl_h5_create(path, RL_H5_APPEND, b.sim, &meta, &err) == NULL &&
          strstr(err.msg, "clamp 1: rod 1 node 1 in the file, rod 1 node 3 in the sim"),
          "another clamped node: %s", err.msg);
  }
  rl_sim_free(b.sim);
  rl_loads_free(lb);
  rl_rod_free(b.rod);
  sim_of(&b, &euler, 0, &lb);
  CHECK(rl_h5_create(path, RL_H5_APPEND, b.sim, NULL, &err) == NULL &&
        strstr(err.msg, "1 clamp(s) in the file, 0 in the sim") &&
        strstr(err.msg, "the file has /work") &&
        strstr(err.msg, "the file records { \"parts\" }, the run asks for neither"),
        "without the file's clamps and record: %s", err.msg);
  rl_sim_free(b.sim);
  rl_rod_free(b.rod);
  rl_sim_free(a.sim);
  rl_loads_free(la);
  rl_rod_free(a.rod);
}

/* A bdf file continued with other per-run settings: each /runs/K has its own. */
/*
** A file written before a key of the sim's table existed (here: its contact
** and hydrodynamics attributes removed) ran with that key's default: it is
** restored and continued by a sim at the default, refused, saying so, by
** one that is not.
*/
static void test_older_file(void) {
  const char *path = "test_restart_older.h5";
  const rl_sim_params euler = {8.9e-8, 0.5, DT};
  rl_err err;
  run a;
  rl_loads *la;
  sim_of(&a, &euler, 0, &la);
  CHECK(write_steps(&a, path, RL_H5_OVERWRITE, 0, &err) == RL_OK, "%s", err.msg);
  hid_t f = H5Fopen(path, H5F_ACC_RDWR, H5P_DEFAULT);
  CHECK(f >= 0 && H5Adelete(f, "contact_distance") >= 0 && H5Adelete(f, "contact_stiffness") >= 0 &&
        H5Adelete(f, "hydrodynamics") >= 0, "the attributes removed");
  H5Fclose(f);
  CHECK(rl_h5_restore(a.sim, path, -1, NULL, &err) == RL_OK, "restored: %s", err.msg);
  CHECK(write_steps(&a, path, RL_H5_APPEND, 0, &err) == RL_OK, "continued: %s", err.msg);
  rl_sim_params p = euler;
  p.contact.distance = 0.2, p.contact.stiffness = 1;
  run b;
  rl_loads *lb;
  sim_of(&b, &p, 0, &lb);
  CHECK(rl_h5_restore(b.sim, path, -1, NULL, &err) == RL_EINVAL &&
        strstr(err.msg, "contact_distance = 0 in the file (not recorded: the file predates it"),
        "%s", err.msg);
  rl_sim_free(b.sim);
  rl_rod_free(b.rod);
  rl_sim_free(a.sim);
  rl_rod_free(a.rod);
  remove(path);
}

static void test_run_settings(void) {
  const char *path = "test_restart_rtol.h5";
  rl_sim_params p = {8.9e-8, 0.5, 0, RL_BDF};
  rl_err err;
  rl_loads *l;
  run a;
  sim_of(&a, &p, 0, &l);
  CHECK(write_steps(&a, path, RL_H5_OVERWRITE, 0, &err) == RL_OK, "%s", err.msg);
  p.rtol = 1e-2, p.max_order = 2, p.linsol = RL_LINSOL_DENSE;
  run b;
  sim_of(&b, &p, 0, &l);
  rl_sim_set_threads(b.sim, 1, NULL);
  CHECK(rl_h5_restore(b.sim, path, -1, NULL, &err) == RL_OK, "%s", err.msg);
  CHECK(write_steps(&b, path, RL_H5_APPEND, 0, &err) == RL_OK, "%s", err.msg);
  rl_h5file *f = rl_h5file_open(path, &err);
  double v[2] = {0, 0};
  char s[16] = "";
  CHECK(f && rl_h5file_attr_numbers(f, "/runs/2", "rtol", v, 1, &err) == 0 && v[0] == 1e-2,
        "/runs/2 has rtol 1e-2: %g", v[0]);
  CHECK(f && rl_h5file_attr_numbers(f, "/runs/1", "rtol", v + 1, 1, &err) == 0 && v[1] == 1e-6,
        "/runs/1 has rtol 1e-6: %g", v[1]);
  CHECK(f && rl_h5file_attr_numbers(f, "/runs/2", "max_order", v, 1, &err) == 0 && v[0] == 2 &&
        rl_h5file_attr_numbers(f, "/runs/2", "threads", v, 1, &err) == 0 && v[0] == 1 &&
        rl_h5file_attr_string(f, "/runs/2", "linsol", s, sizeof s, &err) == 0 &&
        strcmp(s, "dense") == 0, "/runs/2's max_order, threads, linsol: %s", err.msg);
  CHECK(f && rl_h5file_attr_numbers(f, "/runs/2", "atol", v, 1, &err) == 0 &&
        rl_h5file_attr_numbers(f, "/runs/2", "dt_max", v, 1, &err) == 0 &&
        rl_h5file_attr_numbers(f, "/runs/2", "dt_init", v, 1, &err) == 0, "atol, dt_max, dt_init");
  rl_h5file_close(f);
  run_free(&a);
  run_free(&b);
}

int main(void) {
  test_identity();
  test_older_file();
  test_run_settings();
  test_continue();
  test_restore_refusals();
  test_changes();
  return check_report("test_restart");
}
