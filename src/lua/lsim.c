/*
** rodlab.sim: rods in one Stokes flow, stepped by forward Euler; sim:run
** with stopping criteria, HDF5 output and progress.
*/
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "io/h5out.h"
#include "lua/lrodlab.h"

#define SCENARIO_KEY "rodlab.scenario"
#define ARGS_KEY "rodlab.args"

typedef struct lsim {
  rl_sim *sim;
} lsim;

rl_sim *rl_lua_checksim(lua_State *L, int idx) {
  lsim *s = luaL_checkudata(L, idx, RL_SIM_MT);
  if (!s->sim) luaL_error(L, "attempt to use a closed sim");
  return s->sim;
}

/* The rods table of the sim at idx, pushed. */
static void push_rods(lua_State *L, int idx) { lua_getiuservalue(L, idx, 1); }

/* Before C evaluates any Omega callback: which Lua state runs it. */
static void bind_rods(lua_State *L, int idx) {
  push_rods(L, idx);
  lua_Integer n = luaL_len(L, -1);
  for (lua_Integer i = 1; i <= n; i++) {
    lua_geti(L, -1, i);
    ((rl_lrod *)lua_touserdata(L, -1))->L = L;
    lua_pop(L, 1);
  }
  lua_pop(L, 1);
}

static const char *const sim_keys[] = {"rods", "mu", "eps", "dt", "threads", NULL};

/* rodlab.sim{ rods = {rod, ...}, mu =, eps =, dt = [, threads =] } */
static int l_sim(lua_State *L) {
  const char *fn = "rodlab.sim";
  rl_opt_check(L, 1, fn, sim_keys);
  rl_sim_params p;
  p.mu = rl_opt_number(L, 1, fn, "mu", 0, 1);
  p.eps = rl_opt_number(L, 1, fn, "eps", 0, 1);
  p.dt = rl_opt_number(L, 1, fn, "dt", 0, 1);
  if (!(p.mu > 0) || !isfinite(p.mu))
    return luaL_error(L, "%s: 'mu' must be a positive viscosity (g um^-1 s^-1), got %f", fn, p.mu);
  if (!(p.eps > 0) || !isfinite(p.eps))
    return luaL_error(L, "%s: 'eps' must be a positive blob radius (um), got %f", fn, p.eps);
  if (!(p.dt > 0) || !isfinite(p.dt))
    return luaL_error(L, "%s: 'dt' must be a positive time step (s), got %f", fn, p.dt);
  lua_Integer threads = rl_opt_integer(L, 1, fn, "threads", 0, 0);
  if (rl_opt_has(L, 1, "threads") && threads < 1)
    return luaL_error(L, "%s: 'threads' must be >= 1, got %d", fn, (int)threads);
  if (lua_getfield(L, 1, "rods") != LUA_TTABLE)
    return luaL_error(L, "%s: 'rods' must be a table of rods, e.g. rods = { rod }", fn);
  int rods = lua_gettop(L);
  lua_Integer nr = luaL_len(L, rods);
  if (nr < 1) return luaL_error(L, "%s: 'rods' is empty", fn);
  rl_rod **list = lua_newuserdatauv(L, (size_t)nr * sizeof *list, 0);
  lua_createtable(L, (int)nr, 0); /* the sim's own copy: keeps the rods alive */
  for (lua_Integer i = 1; i <= nr; i++) {
    lua_geti(L, rods, i);
    if (!luaL_testudata(L, -1, RL_ROD_MT)) {
      char val[80];
      return luaL_error(L, "%s: rods[%d] must be a rodlab.rod, got %s", fn, (int)i,
                        rl_lua_describe(L, -1, val, sizeof val));
    }
    list[i - 1] = rl_lua_checkrod(L, -1);
    for (lua_Integer j = 1; j < i; j++)
      if (list[j - 1] == list[i - 1])
        return luaL_error(L, "%s: rods[%d] is rods[%d] again", fn, (int)i, (int)j);
    lua_rawseti(L, -2, i);
  }
  lsim *s = lua_newuserdatauv(L, sizeof *s, 1);
  s->sim = NULL;
  luaL_setmetatable(L, RL_SIM_MT);
  lua_insert(L, -2);
  lua_setiuservalue(L, -2, 1);
  s->sim = rl_sim_new(&p, list, (size_t)nr);
  if (!s->sim) return luaL_error(L, "%s: cannot create the sim (out of memory?)", fn);
  if (threads > 0 && rl_sim_set_threads(s->sim, (int)threads))
    return luaL_error(L, "%s: cannot use %d threads", fn, (int)threads);
  for (lua_Integer i = 1; i <= nr; i++) {
    lua_geti(L, rods, i);
    ((rl_lrod *)lua_touserdata(L, -1))->nsims++;
    lua_pop(L, 1);
  }
  return 1;
}

/* Raise the sim's error after a failed C call; rc from rl_sim_*. */
static int sim_error(lua_State *L, rl_sim *sim, const char *fn, int rc) {
  if (rc == RL_ECALLBACK) {
    lua_getfield(L, LUA_REGISTRYINDEX, RL_OMEGA_ERROR_KEY);
    return luaL_error(L, "%s: %s: %s", fn, rl_sim_error(sim), lua_tostring(L, -1));
  }
  return luaL_error(L, "%s: %s", fn, rl_sim_error(sim));
}

/* sim:step([n = 1]) -> sim */
static int s_step(lua_State *L) {
  rl_sim *sim = rl_lua_checksim(L, 1);
  lua_Integer n = luaL_optinteger(L, 2, 1);
  if (n < 0) return luaL_error(L, "sim:step: the number of steps must be >= 0, got %d", (int)n);
  bind_rods(L, 1);
  rl_sim_invalidate(sim);
  int rc = rl_sim_step(sim, (long)n);
  if (rc) return sim_error(L, sim, "sim:step", rc);
  lua_settop(L, 1);
  return 1;
}

/* sim:energy() -> { total, bend, twist, shear, stretch, tether } in fJ, over
   all rods; a second table holds one such table per rod */
static int s_energy(lua_State *L) {
  rl_sim *sim = rl_lua_checksim(L, 1);
  size_t nr = rl_sim_nrods(sim);
  rl_energy *per = lua_newuserdatauv(L, nr * sizeof *per, 0);
  rl_energy tot;
  bind_rods(L, 1);
  rl_sim_invalidate(sim);
  int rc = rl_sim_energy(sim, &tot, per);
  if (rc) return sim_error(L, sim, "sim:energy", rc);
  rl_lua_push_energy(L, &tot);
  lua_createtable(L, (int)nr, 0);
  for (size_t i = 0; i < nr; i++) {
    rl_lua_push_energy(L, &per[i]);
    lua_rawseti(L, -2, (lua_Integer)i + 1);
  }
  return 2;
}

/* Per rod { {x,y,z}, ... } of u (which = 0) or omega (which = 1). */
static int push_flow(lua_State *L, const char *fn, int which) {
  rl_sim *sim = rl_lua_checksim(L, 1);
  bind_rods(L, 1);
  rl_sim_invalidate(sim);
  const double *v = which ? rl_sim_angular_velocities(sim) : rl_sim_velocities(sim);
  if (!v) return sim_error(L, sim, fn, RL_ECALLBACK);
  size_t nr = rl_sim_nrods(sim);
  lua_createtable(L, (int)nr, 0);
  for (size_t i = 0; i < nr; i++) {
    size_t n = rl_rod_n(rl_sim_rod(sim, i));
    lua_createtable(L, (int)n, 0);
    for (size_t k = 0; k < n; k++) {
      lua_createtable(L, 3, 0);
      for (int c = 0; c < 3; c++) {
        lua_pushnumber(L, v[3 * k + c]);
        lua_rawseti(L, -2, c + 1);
      }
      lua_rawseti(L, -2, (lua_Integer)k + 1);
    }
    v += 3 * n;
    lua_rawseti(L, -2, (lua_Integer)i + 1);
  }
  if (nr == 1) lua_geti(L, -1, 1); /* one rod: its nodes directly */
  return 1;
}

/* sim:velocities() -> u at each node (um/s): { {x,y,z}, ... } for one rod,
   else one such table per rod */
static int s_velocities(lua_State *L) { return push_flow(L, "sim:velocities", 0); }

/* sim:angular_velocities() -> omega at each node (rad/s), same shape */
static int s_angular_velocities(lua_State *L) {
  return push_flow(L, "sim:angular_velocities", 1);
}

/* sim:rods() -> { rod, ... } */
static int s_rods(lua_State *L) {
  rl_lua_checksim(L, 1);
  push_rods(L, 1);
  lua_Integer n = luaL_len(L, -1);
  lua_createtable(L, (int)n, 0);
  for (lua_Integer i = 1; i <= n; i++) {
    lua_geti(L, -2, i);
    lua_rawseti(L, -2, i);
  }
  return 1;
}

/* sim:threads([n]) -> current thread count (sets it first if n given) */
static int s_threads(lua_State *L) {
  rl_sim *sim = rl_lua_checksim(L, 1);
  if (!lua_isnoneornil(L, 2)) {
    lua_Integer n = luaL_checkinteger(L, 2);
    if (n < 1 || rl_sim_set_threads(sim, (int)n))
      return luaL_error(L, "sim:threads: cannot use %d threads", (int)n);
  }
  lua_pushinteger(L, rl_sim_threads(sim));
  return 1;
}

/* ---------- sim:run ---------- */

/* The output file of a run, closed by __close however the run ends. */
typedef struct run_out {
  rl_h5 *h5;
  rl_sim *sim;
} run_out;

#define RUN_OUT_MT "rodlab.runoutput"

/* Record the reason and the sim's final step count, close. */
static int finish_output(run_out *o, const char *why, char *err, size_t len) {
  if (!o->h5) return 0;
  rl_h5_set_final_step(o->h5, rl_sim_steps(o->sim));
  int rc = rl_h5_close(o->h5, why, err, len);
  o->h5 = NULL;
  return rc;
}

static int out_close(lua_State *L) {
  run_out *o = luaL_checkudata(L, 1, RUN_OUT_MT);
  char err[256];
  /* A run ended by an error: the error object says why. */
  finish_output(o, lua_isstring(L, 2) ? lua_tostring(L, 2) : "error", err, sizeof err);
  return 0;
}

static const char *const run_keys[] = {"t_end", "steps", "stop", "check_every", "output",
                                       "every", "overwrite", "progress", NULL};
static const char *const stop_keys[] = {"energy_below", NULL};

typedef struct run_cfg {
  long target;         /* absolute step count to stop at, or -1 */
  const char *bound;   /* "t_end" or "steps" */
  double energy_below; /* NAN: none */
  int stop_fn;         /* stack index of a Lua stop function, or 0 */
  long check_every;
  long every;
  int progress;
} run_cfg;

/* Collect the run's metadata. Leaves one table on the stack that anchors
   every string the pointers in meta refer to. */
static void push_meta(lua_State *L, rl_h5_meta *meta) {
  memset(meta, 0, sizeof *meta);
  lua_newtable(L);
  int keep = lua_gettop(L);
  if (lua_getfield(L, LUA_REGISTRYINDEX, SCENARIO_KEY) == LUA_TTABLE) {
    lua_getfield(L, -1, "path");
    meta->scenario_path = lua_tostring(L, -1);
    lua_rawseti(L, keep, 1);
    lua_getfield(L, -1, "source");
    meta->scenario_source = lua_tostring(L, -1);
    lua_rawseti(L, keep, 2);
  }
  lua_pop(L, 1);
  if (lua_getglobal(L, "arg") == LUA_TTABLE) { /* arg[0] arg[1] ... as the CLI set them */
    int argt = lua_gettop(L), parts = 0;
    for (lua_Integer i = 0;; i++) {
      if (lua_geti(L, argt, i) == LUA_TNIL) {
        lua_pop(L, 1);
        break;
      }
      if (!lua_isstring(L, -1)) {
        lua_pop(L, 1);
        lua_pushliteral(L, "?");
      }
      if (i) {
        lua_pushliteral(L, " ");
        lua_insert(L, -2);
        parts++;
      }
      parts++;
    }
    lua_concat(L, parts);
    meta->command_line = lua_tostring(L, -1);
    lua_rawseti(L, keep, 3);
  }
  lua_pop(L, 1);
  if (lua_getfield(L, LUA_REGISTRYINDEX, ARGS_KEY) == LUA_TTABLE) {
    int at = lua_gettop(L);
    size_t np = 0;
    lua_pushnil(L);
    while (lua_next(L, at)) {
      lua_pop(L, 1);
      np++;
    }
    const char **names = lua_newuserdatauv(L, (np + 1) * sizeof *names, 0);
    lua_rawseti(L, keep, 4);
    const char **vals = lua_newuserdatauv(L, (np + 1) * sizeof *vals, 0);
    lua_rawseti(L, keep, 5);
    size_t i = 0;
    lua_pushnil(L);
    while (lua_next(L, at)) {
      names[i] = lua_tostring(L, -2); /* keys are strings, anchored by the args table */
      vals[i] = luaL_tolstring(L, -1, NULL);
      lua_rawseti(L, keep, 10 + (lua_Integer)i);
      lua_pop(L, 1);
      i++;
    }
    meta->nparams = np;
    meta->param_names = names;
    meta->param_values = vals;
  }
  lua_pop(L, 1);
}

static double now_seconds(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void show_progress(rl_sim *sim, const run_cfg *c, long start, double t0, int final) {
  rl_energy e;
  rl_sim_energy(sim, &e, NULL);
  long done = rl_sim_steps(sim) - start;
  double el = now_seconds() - t0;
  char eta[64] = "";
  if (c->target >= 0 && done > 0) {
    double rem = el / (double)done * (double)(c->target - rl_sim_steps(sim));
    snprintf(eta, sizeof eta, "  ETA %dm%02ds", (int)(rem / 60), (int)fmod(rem, 60));
  }
  fprintf(stderr, "\r  step %ld", rl_sim_steps(sim));
  if (c->target >= 0) fprintf(stderr, "/%ld", c->target);
  fprintf(stderr, "  t = %.6g s  E = %.6g fJ%s   ", rl_sim_time(sim), e.total, eta);
  if (final) fputc('\n', stderr);
  fflush(stderr);
}

/* Nonzero if a stop criterion holds for the current state; sets *why. */
static int check_stop(lua_State *L, rl_sim *sim, const run_cfg *c, const char **why) {
  if (!isnan(c->energy_below)) {
    rl_energy e;
    int rc = rl_sim_energy(sim, &e, NULL);
    if (rc) sim_error(L, sim, "sim:run", rc);
    if (e.total <= c->energy_below) {
      *why = "energy_below";
      return 1;
    }
  }
  if (c->stop_fn) {
    lua_pushvalue(L, c->stop_fn);
    lua_pushvalue(L, 1);
    lua_call(L, 1, 1);
    int stop = lua_toboolean(L, -1);
    lua_pop(L, 1);
    if (stop) {
      *why = "stop";
      return 1;
    }
  }
  return 0;
}

/*
** sim:run{ t_end = | steps =, stop = { energy_below = } | function(sim),
**          check_every = 1, output = "run.h5", every = 1000, overwrite = false,
**          progress = <stderr is a terminal> }
** -> reason ("t_end", "steps", "energy_below", "stop"), { steps =, t =, wall = }
*/
static int s_run(lua_State *L) {
  const char *fn = "sim:run";
  rl_sim *sim = rl_lua_checksim(L, 1);
  rl_opt_check(L, 2, fn, run_keys);
  run_cfg c = {-1, NULL, NAN, 0, 1, 1000, isatty(2)};
  const double dt = rl_sim_params_get(sim).dt;
  long start = rl_sim_steps(sim);
  if (rl_opt_has(L, 2, "t_end")) {
    double t_end = rl_opt_number(L, 2, fn, "t_end", 0, 1);
    if (!isfinite(t_end) || t_end < rl_sim_time(sim))
      return luaL_error(L, "%s: 't_end' = %f s is before the current time %f s", fn, t_end,
                        rl_sim_time(sim));
    c.target = lround(t_end / dt); /* t = steps * dt */
    c.bound = "t_end";
  }
  if (rl_opt_has(L, 2, "steps")) {
    if (c.bound) return luaL_error(L, "%s: give 't_end' or 'steps', not both", fn);
    lua_Integer n = rl_opt_integer(L, 2, fn, "steps", 0, 1);
    if (n < 0) return luaL_error(L, "%s: 'steps' must be >= 0, got %d", fn, (int)n);
    c.target = start + (long)n;
    c.bound = "steps";
  }
  int t = lua_getfield(L, 2, "stop");
  if (t == LUA_TFUNCTION) {
    c.stop_fn = lua_gettop(L);
  } else if (t == LUA_TTABLE) {
    rl_opt_check(L, -1, "sim:run stop", stop_keys);
    c.energy_below = rl_opt_number(L, -1, "sim:run stop", "energy_below", NAN, 1);
    lua_pop(L, 1);
  } else if (t != LUA_TNIL) {
    char val[80];
    return luaL_error(L, "%s: 'stop' must be { energy_below = E } or a function(sim), got %s", fn,
                      rl_lua_describe(L, -1, val, sizeof val));
  } else {
    lua_pop(L, 1);
  }
  if (!c.bound && !c.stop_fn && isnan(c.energy_below))
    return luaL_error(L, "%s: give 't_end', 'steps' or a 'stop' criterion", fn);
  c.check_every = (long)rl_opt_integer(L, 2, fn, "check_every", 1, 0);
  if (c.check_every < 1)
    return luaL_error(L, "%s: 'check_every' must be >= 1, got %d", fn, (int)c.check_every);
  const char *output = rl_opt_string(L, 2, fn, "output", NULL, 0);
  c.every = (long)rl_opt_integer(L, 2, fn, "every", 1000, 0);
  if (c.every < 1) return luaL_error(L, "%s: 'every' must be >= 1, got %d", fn, (int)c.every);
  if (!output && rl_opt_has(L, 2, "every"))
    return luaL_error(L, "%s: 'every' needs 'output'", fn);
  int overwrite = rl_opt_boolean(L, 2, fn, "overwrite", 0);
  c.progress = rl_opt_boolean(L, 2, fn, "progress", c.progress);

  rl_lua_warn_unread_args(L);
  bind_rods(L, 1);
  rl_sim_invalidate(sim);
  run_out *o = lua_newuserdatauv(L, sizeof *o, 0);
  o->h5 = NULL;
  o->sim = sim;
  luaL_setmetatable(L, RUN_OUT_MT);
  int oidx = lua_gettop(L);
  lua_toclose(L, oidx);
  char err[512];
  if (output) {
    rl_h5_meta meta;
    push_meta(L, &meta);
    o->h5 = rl_h5_create(output, overwrite, sim, &meta, err, sizeof err);
    if (!o->h5) return luaL_error(L, "%s: output: %s", fn, err);
    if (rl_h5_append(o->h5, sim, err, sizeof err))
      return luaL_error(L, "%s: output: %s", fn, err);
  }
  const int has_stop = c.stop_fn || !isnan(c.energy_below);
  double t0 = now_seconds(), last_shown = t0;
  const char *why = NULL;
  int rc = RL_OK;
  long last_written = rl_sim_steps(sim);
  for (;;) {
    long done = rl_sim_steps(sim) - start;
    if (has_stop && done % c.check_every == 0 && check_stop(L, sim, &c, &why)) break;
    if (c.target >= 0 && rl_sim_steps(sim) >= c.target) {
      why = c.bound;
      break;
    }
    /* step to the next check, output or bound, whichever comes first */
    long n = has_stop ? c.check_every - done % c.check_every : LONG_MAX;
    long to_out = c.every - rl_sim_steps(sim) % c.every;
    if (output && to_out < n) n = to_out;
    if (c.target >= 0 && c.target - rl_sim_steps(sim) < n) n = c.target - rl_sim_steps(sim);
    if (c.progress && n > 1000) n = 1000;
    rc = rl_sim_step(sim, n);
    if (rc) break;
    if (output && rl_sim_steps(sim) % c.every == 0) {
      if (rl_h5_append(o->h5, sim, err, sizeof err))
        return luaL_error(L, "%s: output: %s", fn, err);
      last_written = rl_sim_steps(sim);
    }
    if (c.progress) {
      double tn = now_seconds();
      if (tn - last_shown > 0.25) {
        show_progress(sim, &c, start, t0, 0);
        last_shown = tn;
      }
    }
  }
  if (c.progress) show_progress(sim, &c, start, t0, 1);
  if (rc) {
    /* keep what was computed: the last good state is written, then the error */
    char msg[700];
    snprintf(msg, sizeof msg, "%s", rl_sim_error(sim));
    if (rc == RL_ECALLBACK) {
      lua_getfield(L, LUA_REGISTRYINDEX, RL_OMEGA_ERROR_KEY);
      snprintf(msg, sizeof msg, "%s: %s", rl_sim_error(sim), lua_tostring(L, -1));
      lua_pop(L, 1);
    }
    if (o->h5 && last_written != rl_sim_steps(sim) && rc != RL_ECALLBACK)
      rl_h5_append(o->h5, sim, err, sizeof err);
    finish_output(o, msg, err, sizeof err);
    return luaL_error(L, "%s: %s%s%s", fn, msg, output ? "; output kept in " : "",
                      output ? output : "");
  }
  if (o->h5) {
    if (last_written != rl_sim_steps(sim) && rl_h5_append(o->h5, sim, err, sizeof err))
      return luaL_error(L, "%s: output: %s", fn, err);
    if (finish_output(o, why, err, sizeof err)) return luaL_error(L, "%s: output: %s", fn, err);
  }
  lua_pushstring(L, why);
  lua_createtable(L, 0, 3);
  lua_pushinteger(L, rl_sim_steps(sim) - start);
  lua_setfield(L, -2, "steps");
  lua_pushnumber(L, rl_sim_time(sim));
  lua_setfield(L, -2, "t");
  lua_pushnumber(L, now_seconds() - t0);
  lua_setfield(L, -2, "wall");
  return 2;
}

static int s_gc(lua_State *L) {
  lsim *s = luaL_checkudata(L, 1, RL_SIM_MT);
  if (!s->sim) return 0;
  rl_sim_free(s->sim);
  s->sim = NULL;
  /* the rods may be closed now */
  if (lua_getiuservalue(L, 1, 1) == LUA_TTABLE) {
    lua_Integer n = luaL_len(L, -1);
    for (lua_Integer i = 1; i <= n; i++) {
      lua_geti(L, -1, i);
      rl_lrod *r = lua_touserdata(L, -1);
      if (r && r->nsims > 0) r->nsims--;
      lua_pop(L, 1);
    }
  }
  return 0;
}

static int s_tostring(lua_State *L) {
  lsim *s = luaL_checkudata(L, 1, RL_SIM_MT);
  if (!s->sim) {
    lua_pushliteral(L, "rodlab.sim (closed)");
    return 1;
  }
  rl_sim_params p = rl_sim_params_get(s->sim);
  char buf[200];
  snprintf(buf, sizeof buf, "rodlab.sim: %zu rod(s), %zu nodes, mu = %g, eps = %g, dt = %g, "
           "t = %.9g s, %ld steps", rl_sim_nrods(s->sim), rl_sim_nodes(s->sim), p.mu, p.eps,
           p.dt, rl_sim_time(s->sim), rl_sim_steps(s->sim));
  lua_pushstring(L, buf);
  return 1;
}

/* sim.t, sim.steps, sim.mu, sim.eps, sim.dt; anything else from the methods */
static int s_index(lua_State *L) {
  lsim *s = luaL_checkudata(L, 1, RL_SIM_MT);
  const char *k = luaL_checkstring(L, 2);
  if (s->sim) {
    rl_sim_params p = rl_sim_params_get(s->sim);
    if (strcmp(k, "t") == 0) {
      lua_pushnumber(L, rl_sim_time(s->sim));
      return 1;
    }
    if (strcmp(k, "steps") == 0) {
      lua_pushinteger(L, rl_sim_steps(s->sim));
      return 1;
    }
    if (strcmp(k, "mu") == 0) {
      lua_pushnumber(L, p.mu);
      return 1;
    }
    if (strcmp(k, "eps") == 0) {
      lua_pushnumber(L, p.eps);
      return 1;
    }
    if (strcmp(k, "dt") == 0) {
      lua_pushnumber(L, p.dt);
      return 1;
    }
  }
  lua_getfield(L, lua_upvalueindex(1), k);
  return 1;
}

static const luaL_Reg sim_methods[] = {
  {"step", s_step},
  {"run", s_run},
  {"energy", s_energy},
  {"velocities", s_velocities},
  {"angular_velocities", s_angular_velocities},
  {"rods", s_rods},
  {"threads", s_threads},
  {NULL, NULL}
};

static const luaL_Reg sim_metamethods[] = {
  {"__gc", s_gc},
  {"__close", s_gc},
  {"__tostring", s_tostring},
  {NULL, NULL}
};

static const luaL_Reg sim_funcs[] = {
  {"sim", l_sim},
  {NULL, NULL}
};

void rl_lua_open_sim(lua_State *L) {
  luaL_newmetatable(L, RL_SIM_MT);
  luaL_setfuncs(L, sim_metamethods, 0);
  luaL_newlibtable(L, sim_methods);
  luaL_setfuncs(L, sim_methods, 0);
  lua_pushcclosure(L, s_index, 1);
  lua_setfield(L, -2, "__index");
  lua_pop(L, 1);
  luaL_newmetatable(L, RUN_OUT_MT);
  lua_pushcfunction(L, out_close);
  lua_setfield(L, -2, "__close");
  lua_pushcfunction(L, out_close);
  lua_setfield(L, -2, "__gc");
  lua_pop(L, 1);
  luaL_setfuncs(L, sim_funcs, 0);
}
