/*
** The run loop (run.h): check before every step, record at the output
** cadence, show progress, and keep the last good state however the run
** ends.
*/
#include "step/run.h"

#include <limits.h>
#include <math.h>
#include <time.h>

void rl_run_opts_init(rl_run_opts *o) {
  o->steps = -1;
  o->t_end = NAN;
  o->energy_stop = 0;
  o->energy_below = 0;
  o->stop = NULL;
  o->stop_ctx = NULL;
  o->check_every = 1;
  o->sink = NULL;
  o->every = 1000;
  o->every_t = NAN;
  o->progress = NULL;
}

static double now_seconds(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int is_euler(const rl_sim *sim) { return rl_sim_params_get(sim).method == RL_EULER; }

/* The absolute step to stop at, or -1 for none (bdf: t_end bounds the time). */
static long target_step(const rl_sim *sim, const rl_run_opts *o) {
  if (o->steps >= 0) return rl_sim_steps(sim) + o->steps;
  if (!isnan(o->t_end) && is_euler(sim))
    return lround(o->t_end / rl_sim_params_get(sim).dt); /* t = steps dt */
  return -1;
}

/* Euler's records of every_t: every n steps, n dt = every_t. */
static long euler_every(const rl_sim *sim, double every_t) {
  return lround(every_t / rl_sim_params_get(sim).dt);
}

int rl_run_check(const rl_sim *sim, const rl_run_opts *o, rl_err *err) {
  const int bound = o->steps >= 0 || !isnan(o->t_end);
  if (o->steps >= 0 && !isnan(o->t_end))
    return rl_err_set(err, RL_EINVAL, "give 't_end' or 'steps', not both");
  if (!bound && !o->energy_stop && !o->stop)
    return rl_err_set(err, RL_EINVAL, "give 't_end', 'steps' or a 'stop' criterion");
  if (o->steps < -1) return rl_err_set(err, RL_EINVAL, "'steps' must be >= 0, got %ld", o->steps);
  if (o->steps > LONG_MAX - rl_sim_steps(sim))
    return rl_err_set(err, RL_EINVAL, "'steps' = %ld would take the step count past %ld",
                      o->steps, LONG_MAX);
  if (!isnan(o->t_end)) {
    double dt = rl_sim_params_get(sim).dt;
    if (!isfinite(o->t_end) || o->t_end < rl_sim_time(sim))
      return rl_err_set(err, RL_EINVAL, "'t_end' = %g s is before the current time %g s",
                        o->t_end, rl_sim_time(sim));
    if (is_euler(sim) && o->t_end / dt > (double)(LONG_MAX / 2))
      return rl_err_set(err, RL_EINVAL, "'t_end' = %g s is more steps of dt = %g s than "
                        "a step count holds", o->t_end, dt);
  }
  if (o->energy_stop && isnan(o->energy_below))
    return rl_err_set(err, RL_EINVAL, "'energy_below' must be a number, got nan");
  if (o->check_every < 1)
    return rl_err_set(err, RL_EINVAL, "'check_every' must be >= 1, got %ld", o->check_every);
  if (o->every < 1) return rl_err_set(err, RL_EINVAL, "'every' must be >= 1, got %ld", o->every);
  if (!isnan(o->every_t)) {
    if (!(o->every_t > 0) || !isfinite(o->every_t))
      return rl_err_set(err, RL_EINVAL, "'every_t' must be a positive time, got %g", o->every_t);
    double dt = rl_sim_params_get(sim).dt;
    long n = is_euler(sim) ? euler_every(sim, o->every_t) : 1;
    if (is_euler(sim) && (n < 1 || fabs((double)n * dt - o->every_t) > 1e-9 * o->every_t))
      return rl_err_set(err, RL_EINVAL, "'every_t' = %g s is not a multiple of dt = %g s "
                        "(method \"euler\" has states at multiples of dt only)", o->every_t, dt);
  }
  return RL_OK;
}

static void show_progress(rl_sim *sim, FILE *f, long target, long start, double t0,
                          double t_start, double t_end, int final) {
  rl_energy e;
  if (rl_sim_energy(sim, &e, NULL, NULL)) e.total = NAN;
  long done = rl_sim_steps(sim) - start;
  double el = now_seconds() - t0;
  char eta[64] = "";
  double rem = NAN;
  if (target >= 0 && done > 0) rem = el / (double)done * (double)(target - rl_sim_steps(sim));
  if (target < 0 && !isnan(t_end) && rl_sim_time(sim) > t_start) /* bdf: by the time */
    rem = el / (rl_sim_time(sim) - t_start) * (t_end - rl_sim_time(sim));
  if (isfinite(rem))
    snprintf(eta, sizeof eta, "  ETA %dm%02ds", (int)(rem / 60), (int)fmod(rem, 60));
  fprintf(f, "\r  step %ld", rl_sim_steps(sim));
  if (target >= 0) fprintf(f, "/%ld", target);
  fprintf(f, "  t = %.6g s", rl_sim_time(sim));
  if (target < 0 && !isnan(t_end)) fprintf(f, "/%.6g", t_end);
  fprintf(f, "  E = %.6g%s   ", e.total, eta);
  if (final) fputc('\n', f);
  fflush(f);
}

/* Whether a criterion holds now: sets *why. */
static int check_stop(rl_sim *sim, const rl_run_opts *o, const char **why, int *stop,
                      rl_err *err) {
  *stop = 0;
  if (o->energy_stop) {
    rl_energy e;
    int rc = rl_sim_energy(sim, &e, NULL, err);
    if (rc) return rc;
    if (e.total <= o->energy_below) {
      *why = "energy_below";
      *stop = 1;
      return RL_OK;
    }
  }
  if (o->stop) {
    int rc = o->stop(o->stop_ctx, sim, stop, err);
    if (rc) return rl_err_wrap(err, rc, "the stop function failed at step %ld (t = %.9g s)",
                               rl_sim_steps(sim), rl_sim_time(sim));
    if (*stop) *why = "stop";
  }
  return RL_OK;
}

/* The run's record keeping: the step and time of the last record. */
typedef struct written {
  long step;
  double t;
} written;

static int record(rl_sim *sim, const rl_sink *sink, written *w, rl_err *err) {
  int rc = sink->record(sink->ctx, sim, err);
  if (rc == RL_OK) {
    w->step = rl_sim_steps(sim);
    w->t = rl_sim_time(sim);
  }
  return rc;
}

/* bdf with every_t: the records at the multiples k every_t that the last
   step passed, each the state interpolated there (a multiple the step ended
   on: its end state, shown again if an earlier multiple was); then the state
   the step ended on again. */
static int records_in_step(rl_sim *sim, const rl_run_opts *o, long *k, written *w,
                           rl_err *err) {
  const double t_end = rl_sim_time(sim);
  int rc = RL_OK;
  for (double tk; rc == RL_OK && (tk = (double)*k * o->every_t) <= t_end; ++*k) {
    if (tk < t_end || rl_sim_time(sim) != t_end) rc = rl_sim_show(sim, tk, err);
    if (rc == RL_OK) rc = record(sim, o->sink, w, err);
  }
  if (rl_sim_time(sim) != t_end) {
    int src = rl_sim_show(sim, t_end, rc ? NULL : err);
    if (rc == RL_OK) rc = src;
  }
  return rc;
}

static int loop(rl_sim *sim, const rl_run_opts *o, long target, long start, written *w,
                const char **why, rl_err *err) {
  const int has_stop = o->stop || o->energy_stop;
  const int bdf = !is_euler(sim);
  const int by_time = bdf && o->steps < 0 && !isnan(o->t_end); /* the step ends on t_end */
  const rl_sink *sink = o->sink;
  const int interpolate = sink && bdf && !isnan(o->every_t);
  const long every = !isnan(o->every_t) && !bdf ? euler_every(sim, o->every_t) : o->every;
  long k = interpolate ? (long)floor(rl_sim_time(sim) / o->every_t) + 1 : 0;
  const double t_start = rl_sim_time(sim);
  double t0 = now_seconds(), last_shown = t0;
  int rc = RL_OK;
  if (by_time) rl_sim_set_stop_time(sim, o->t_end);
  if (bdf && o->energy_stop) rl_sim_set_energy_root(sim, 1, o->energy_below);
  for (;;) {
    long done = rl_sim_steps(sim) - start;
    if (has_stop && done % o->check_every == 0) {
      int stop;
      rc = check_stop(sim, o, why, &stop, err);
      if (rc || stop) break;
    }
    if ((target >= 0 && rl_sim_steps(sim) >= target) ||
        (by_time && rl_sim_time(sim) >= o->t_end)) {
      *why = o->steps >= 0 ? "steps" : "t_end";
      break;
    }
    /* step to the next check, record or bound, whichever comes first */
    long n = has_stop ? o->check_every - done % o->check_every : LONG_MAX;
    long to_record = interpolate ? 1 : every - rl_sim_steps(sim) % every;
    if (sink && to_record < n) n = to_record;
    if (target >= 0 && target - rl_sim_steps(sim) < n) n = target - rl_sim_steps(sim);
    if (o->progress && n > 1000) n = 1000;
    rc = rl_sim_step(sim, n, err);
    if (rc) break;
    if (interpolate)
      rc = records_in_step(sim, o, &k, w, err);
    else if (sink && rl_sim_steps(sim) % every == 0)
      rc = record(sim, sink, w, err);
    if (rc) break;
    if (rl_sim_at_root(sim)) { /* bdf located the energy crossing inside the step */
      *why = "energy_below";
      break;
    }
    if (o->progress && now_seconds() - last_shown > 0.25) {
      show_progress(sim, o->progress, target, start, t0, t_start, o->t_end, 0);
      last_shown = now_seconds();
    }
  }
  rl_sim_set_stop_time(sim, NAN);
  rl_sim_set_energy_root(sim, 0, 0);
  if (o->progress) show_progress(sim, o->progress, target, start, t0, t_start, o->t_end, 1);
  return rc;
}

int rl_run(rl_sim *sim, const rl_run_opts *o, rl_run_result *res, rl_err *err) {
  rl_err own;
  if (!err) err = &own; /* the sink is told why, even if the caller is not */
  const rl_sink *sink = o->sink;
  const long start = rl_sim_steps(sim);
  const double t0 = now_seconds();
  const char *why = NULL;
  written w = {-1, NAN};
  int rc = rl_run_check(sim, o, err);
  if (rc == RL_OK && sink) rc = record(sim, sink, &w, err);
  if (rc == RL_OK) rc = loop(sim, o, target_step(sim, o), start, &w, &why, err);
  if (sink) {
    rl_err quiet;
    /* the last good state; if even that fails, the run's own error stands */
    if (w.step >= 0 && (w.step != rl_sim_steps(sim) || w.t != rl_sim_time(sim))) {
      int wrc = sink->record(sink->ctx, sim, rc ? &quiet : err);
      if (rc == RL_OK) rc = wrc;
    }
    int frc = sink->finish(sink->ctx, sim, rc ? err->msg : why, rc ? &quiet : err);
    if (rc == RL_OK) rc = frc;
  }
  if (res) {
    res->reason = why;
    res->steps = rl_sim_steps(sim) - start;
    res->t = rl_sim_time(sim);
    res->wall = now_seconds() - t0;
  }
  return rc;
}
