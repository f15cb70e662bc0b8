/*
** rodlab.sim: rods in one Stokes flow, stepped by forward Euler; sim:run
** parses its options and hands them to the C run loop (step/run.h).
*/
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "io/h5out.h"
#include "lua/lrodlab.h"
#include "step/run.h"
#include "util/mpi.h"
#include "util/pool.h"

/*
** What the sim is doing: C code that may call the rods' Omega functions
** runs in BUSY, where no method of the sim may run (it would evaluate the
** same rods inside their own evaluation); the run loop calls the stop
** function in STOP, between two steps, where queries may run but no step.
** A close asked for while not IDLE waits for the sim to be IDLE again.
*/
enum { IDLE, BUSY, STOP };

typedef struct lsim {
  rl_sim *sim; /* NULL once closed */
  int state;
  int close_pending;
  int ranks; /* the MPI ranks its sums are spread over (1: none) */
} lsim;

static lsim *check_lsim(lua_State *L, int idx) {
  lsim *s = luaL_checkudata(L, idx, RL_SIM_MT);
  if (!s->sim) luaL_error(L, "attempt to use a closed sim");
  return s;
}

rl_sim *rl_lua_checksim(lua_State *L, int idx) { return check_lsim(L, idx)->sim; }

/* The rods table of the sim at idx, pushed. */
static void push_rods(lua_State *L, int idx) { lua_getiuservalue(L, idx, 1); }

/* Before C evaluates any Omega callback: which Lua state runs it. */
static void bind_rods(lua_State *L, int idx) {
  push_rods(L, idx);
  lua_Integer n = (lua_Integer)lua_rawlen(L, -1);
  for (lua_Integer i = 1; i <= n; i++) {
    lua_rawgeti(L, -1, i);
    ((rl_lrod *)lua_touserdata(L, -1))->L = L;
    lua_pop(L, 1);
  }
  lua_pop(L, 1);
}

static void sim_free(lua_State *L, lsim *s, int idx) {
  rl_sim_free(s->sim);
  s->sim = NULL;
  s->close_pending = 0;
  /* the rods may be closed now */
  if (lua_getiuservalue(L, idx, 1) == LUA_TTABLE) {
    lua_Integer n = (lua_Integer)lua_rawlen(L, -1);
    for (lua_Integer i = 1; i <= n; i++) {
      lua_rawgeti(L, -1, i);
      rl_lua_release_rod(L, lua_gettop(L));
      lua_pop(L, 1);
    }
  }
  lua_pop(L, 1);
}

/*
** Enter a method that may evaluate the rods (allowed from IDLE, and for a
** query also from STOP); returns the state to go back to with leave.
*/
static int enter(lua_State *L, lsim *s, const char *fn, int query) {
  if (s->state == BUSY || (s->state == STOP && !query))
    luaL_error(L, "%s: not allowed inside the sim's own %s function", fn,
               s->state == BUSY ? "Omega" : "stop");
  int old = s->state;
  s->state = BUSY;
  bind_rods(L, 1);
  return old;
}

static void leave(lua_State *L, lsim *s, int old) {
  s->state = old;
  if (old == IDLE && s->close_pending) sim_free(L, s, 1);
}

static const char *const sim_keys[] = {"rods", "mu", "eps", "dt", "threads", "distribute",
                                       NULL};

/* rodlab.sim{ rods = {rod, ...}, mu =, eps =, dt = [, threads =] [, distribute =] } */
static int l_sim(lua_State *L) {
  const char *fn = "rodlab.sim";
  rl_opt_check(L, 1, fn, sim_keys);
  rl_sim_params p;
  p.mu = rl_opt_number(L, 1, fn, "mu", 0, 1);
  p.eps = rl_opt_number(L, 1, fn, "eps", 0, 1);
  p.dt = rl_opt_number(L, 1, fn, "dt", 0, 1);
  int threads = (int)rl_opt_range(L, 1, fn, "threads", 1, 0, 1, RL_POOL_MAX_THREADS);
  int distribute = rl_opt_has(L, 1, "distribute") ? rl_opt_boolean(L, 1, fn, "distribute", 0) : -1;
  lua_pushliteral(L, "rods");
  if (lua_rawget(L, 1) != LUA_TTABLE)
    return luaL_error(L, "%s: 'rods' must be a table of rods, e.g. rods = { rod }", fn);
  int rods = lua_gettop(L);
  size_t nr = lua_rawlen(L, rods);
  rl_rod **list = lua_newuserdatauv(L, (nr ? nr : 1) * sizeof *list, 0);
  lua_createtable(L, (int)(nr < INT_MAX ? nr : 0), 0); /* the sim's own: keeps the rods alive */
  for (size_t i = 0; i < nr; i++) {
    lua_rawgeti(L, rods, (lua_Integer)i + 1);
    if (!luaL_testudata(L, -1, RL_ROD_MT)) {
      char val[80];
      return luaL_error(L, "%s: rods[%I] must be a rodlab.rod, got %s", fn, (lua_Integer)i + 1,
                        rl_lua_describe(L, -1, val, sizeof val));
    }
    list[i] = rl_lua_checkrod(L, -1);
    lua_rawseti(L, -2, (lua_Integer)i + 1);
  }
  lsim *s = lua_newuserdatauv(L, sizeof *s, 1);
  s->sim = NULL;
  s->state = IDLE;
  s->close_pending = 0;
  s->ranks = 1;
  luaL_setmetatable(L, RL_SIM_MT);
  lua_insert(L, -2);
  lua_setiuservalue(L, -2, 1);
  rl_err err;
  s->sim = rl_sim_new(&p, list, nr, &err);
  if (!s->sim) return rl_lua_error(L, fn, &err);
  if (rl_sim_set_threads(s->sim, threads, &err)) {
    rl_sim_free(s->sim);
    s->sim = NULL;
    return rl_lua_error(L, fn, &err);
  }
  rl_sim_set_interrupt(s->sim, rl_lua_interrupt(L));
  s->ranks = rl_lua_mpi_attach(L, s->sim, distribute);
  for (size_t i = 0; i < nr; i++) {
    lua_rawgeti(L, rods, (lua_Integer)i + 1);
    ((rl_lrod *)lua_touserdata(L, -1))->nsims++;
    lua_pop(L, 1);
  }
  return 1;
}

/* sim:step([n = 1]) -> sim */
static int s_step(lua_State *L) {
  const char *fn = "sim:step";
  lsim *s = check_lsim(L, 1);
  lua_Integer n = luaL_optinteger(L, 2, 1);
  if (n < 0) return luaL_error(L, "%s: the number of steps must be >= 0, got %I", fn, n);
  if (n > LONG_MAX) return luaL_error(L, "%s: %I steps are too many", fn, n);
  int old = enter(L, s, fn, 0);
  rl_err err;
  int rc = rl_sim_step(s->sim, (long)n, &err);
  leave(L, s, old);
  if (rc) return rl_lua_error(L, fn, &err);
  lua_settop(L, 1);
  return 1;
}

/* sim:energy() -> { total, bend, twist, shear, stretch, tether } over all
   rods; a second table holds one such table per rod */
static int s_energy(lua_State *L) {
  const char *fn = "sim:energy";
  lsim *s = check_lsim(L, 1);
  size_t nr = rl_sim_nrods(s->sim);
  rl_energy *per = lua_newuserdatauv(L, nr * sizeof *per, 0);
  rl_energy tot;
  rl_err err;
  int old = enter(L, s, fn, 1);
  int rc = rl_sim_energy(s->sim, &tot, per, &err);
  leave(L, s, old);
  if (rc) return rl_lua_error(L, fn, &err);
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
  lsim *s = check_lsim(L, 1);
  rl_err err;
  int old = enter(L, s, fn, 1);
  const double *v = which ? rl_sim_angular_velocities(s->sim, &err)
                          : rl_sim_velocities(s->sim, &err);
  leave(L, s, old);
  if (!v) return rl_lua_error(L, fn, &err);
  rl_sim *sim = s->sim;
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
  if (nr == 1) lua_rawgeti(L, -1, 1); /* one rod: its nodes directly */
  return 1;
}

/* sim:velocities() -> u at each node: { {x,y,z}, ... } for one rod, else
   one such table per rod */
static int s_velocities(lua_State *L) { return push_flow(L, "sim:velocities", 0); }

/* sim:angular_velocities() -> omega at each node, same shape */
static int s_angular_velocities(lua_State *L) {
  return push_flow(L, "sim:angular_velocities", 1);
}

/* sim:rods() -> { rod, ... } */
static int s_rods(lua_State *L) {
  check_lsim(L, 1);
  push_rods(L, 1);
  lua_Integer n = (lua_Integer)lua_rawlen(L, -1);
  lua_createtable(L, (int)n, 0);
  for (lua_Integer i = 1; i <= n; i++) {
    lua_rawgeti(L, -2, i);
    lua_rawseti(L, -2, i);
  }
  return 1;
}

/* sim:threads([n]) -> current thread count (sets it first if n given) */
static int s_threads(lua_State *L) {
  rl_sim *sim = rl_lua_checksim(L, 1);
  if (!lua_isnoneornil(L, 2)) {
    rl_err err;
    int n = (int)rl_lua_checkrange(L, 2, "sim:threads", "the thread count", 1, 1,
                                   RL_POOL_MAX_THREADS);
    if (rl_sim_set_threads(sim, n, &err)) return rl_lua_error(L, "sim:threads", &err);
  }
  lua_pushinteger(L, rl_sim_threads(sim));
  return 1;
}

/* sim:stats() -> { steps =, flow_evaluations = }: the work done so far */
static int s_stats(lua_State *L) {
  rl_sim_stats st = rl_sim_stats_get(rl_lua_checksim(L, 1));
  lua_createtable(L, 0, 2);
  lua_pushinteger(L, st.steps);
  lua_setfield(L, -2, "steps");
  lua_pushinteger(L, st.flow_evaluations);
  lua_setfield(L, -2, "flow_evaluations");
  return 1;
}

/* ---------- sim:run ---------- */

/* The Lua stop function at stack index fn, called with the sim at 1. */
typedef struct lua_stop {
  lua_State *L;
  lsim *s;
  int fn;
} lua_stop;

static int call_stop(void *ctx, rl_sim *sim, int *stop, rl_err *err) {
  lua_stop *c = ctx;
  lua_State *L = c->L;
  if (!lua_checkstack(L, 3)) return rl_err_set(err, RL_ECALLBACK, "Lua stack overflow");
  lua_pushvalue(L, c->fn);
  lua_pushvalue(L, 1);
  c->s->state = STOP;
  int status = lua_pcall(L, 1, 1, 0);
  c->s->state = BUSY;
  if (status != LUA_OK) {
    const char *msg = lua_tostring(L, -1);
    rl_err_set(err, RL_ECALLBACK, "%s", msg ? msg : "(error object is not a string)");
    lua_pop(L, 1);
    return RL_ECALLBACK;
  }
  *stop = lua_toboolean(L, -1);
  lua_pop(L, 1);
  return RL_OK;
}

/*
** The sink of a distributed sim's ranks other than 0, which write no file:
** each evaluates the flow whenever rank 0 records it (an evaluation is
** collective), and nothing else.
*/
static int follow_record(void *ctx, rl_sim *sim, rl_err *err) {
  return rl_sim_velocities(sim, err) ? RL_OK : err->code;
}

static int follow_finish(void *ctx, rl_sim *sim, const char *why, rl_err *err) { return RL_OK; }

static const char *const run_keys[] = {"t_end", "steps", "stop", "check_every", "output",
                                       "every", "overwrite", "progress", NULL};
static const char *const stop_keys[] = {"energy_below", NULL};

/*
** sim:run{ t_end = | steps =, stop = { energy_below = } | function(sim),
**          check_every = 1, output = "run.h5", every = 1000, overwrite = false,
**          progress = <stderr is a terminal> }
** -> reason ("t_end", "steps", "energy_below", "stop"), { steps =, t =, wall = }
*/
static int s_run(lua_State *L) {
  const char *fn = "sim:run";
  check_lsim(L, 1);
  rl_opt_check(L, 2, fn, run_keys);
  rl_run_opts o;
  rl_run_opts_init(&o);
  if (rl_opt_has(L, 2, "t_end")) o.t_end = rl_opt_number(L, 2, fn, "t_end", 0, 1);
  if (rl_opt_has(L, 2, "steps"))
    o.steps = (long)rl_opt_range(L, 2, fn, "steps", 0, 1, 0, LONG_MAX);
  lua_pushliteral(L, "stop");
  int t = lua_rawget(L, 2);
  lua_stop stop = {L, NULL, 0};
  if (t == LUA_TFUNCTION) {
    stop.fn = lua_gettop(L);
    o.stop = call_stop;
    o.stop_ctx = &stop;
  } else if (t == LUA_TTABLE) {
    rl_opt_check(L, -1, "sim:run stop", stop_keys);
    o.energy_stop = 1;
    o.energy_below = rl_opt_number(L, -1, "sim:run stop", "energy_below", 0, 1);
    lua_pop(L, 1);
  } else if (t != LUA_TNIL) {
    char val[80];
    return luaL_error(L, "%s: 'stop' must be { energy_below = E } or a function(sim), got %s", fn,
                      rl_lua_describe(L, -1, val, sizeof val));
  } else {
    lua_pop(L, 1);
  }
  o.check_every = (long)rl_opt_range(L, 2, fn, "check_every", 1, 0, LONG_MIN, LONG_MAX);
  const char *output = rl_opt_string(L, 2, fn, "output", NULL, 0);
  o.every = (long)rl_opt_range(L, 2, fn, "every", 1000, 0, LONG_MIN, LONG_MAX);
  if (!output && rl_opt_has(L, 2, "every"))
    return luaL_error(L, "%s: 'every' needs 'output'", fn);
  int overwrite = rl_opt_boolean(L, 2, fn, "overwrite", 0);
  o.progress = rl_opt_boolean(L, 2, fn, "progress", isatty(2)) ? stderr : NULL;

  lsim *s = check_lsim(L, 1); /* still open after the options were read */
  const int follower = s->ranks > 1 && rl_mpi_rank() != 0; /* rank 0 writes, shows */
  if (follower) o.progress = NULL;
  stop.s = s;
  rl_err err;
  if (rl_run_check(s->sim, &o, &err)) return rl_lua_error(L, fn, &err);
  rl_lua_warn_unread_args(L);
  rl_sink sink;
  if (output && follower) {
    sink = (rl_sink){NULL, follow_record, follow_finish};
    o.sink = &sink;
  } else if (output) {
    rl_h5_meta meta;
    rl_lua_run_meta(L, &meta);
    rl_h5 *h = rl_h5_create(output, overwrite, s->sim, &meta, &err);
    lua_pop(L, 1);
    if (!h) return luaL_error(L, "%s: output: %s", fn, err.msg);
    sink = rl_h5_sink(h);
    o.sink = &sink;
  }
  int old = enter(L, s, fn, 0);
  rl_run_result res;
  int rc = rl_run(s->sim, &o, &res, &err);
  leave(L, s, old);
  if (rc)
    return luaL_error(L, "%s: %s%s%s", fn, err.msg, output ? "; output kept in " : "",
                      output ? output : "");
  lua_pushstring(L, res.reason);
  lua_createtable(L, 0, 3);
  lua_pushinteger(L, res.steps);
  lua_setfield(L, -2, "steps");
  lua_pushnumber(L, res.t);
  lua_setfield(L, -2, "t");
  lua_pushnumber(L, res.wall);
  lua_setfield(L, -2, "wall");
  return 2;
}

/* sim:close(), __gc and __close: a sim running (this is its own stop or Omega function)
   is freed when its run ends. */
static int s_close(lua_State *L) {
  lsim *s = luaL_checkudata(L, 1, RL_SIM_MT);
  if (!s->sim) return 0;
  if (s->state != IDLE)
    s->close_pending = 1;
  else
    sim_free(L, s, 1);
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

/* sim.t, sim.steps, sim.mu, sim.eps, sim.dt, sim.ranks; anything else from the methods */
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
    if (strcmp(k, "ranks") == 0) {
      lua_pushinteger(L, s->ranks);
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
  {"stats", s_stats},
  {"close", s_close},
  {NULL, NULL}
};

static const luaL_Reg sim_metamethods[] = {
  {"__gc", s_close},
  {"__close", s_close},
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
  luaL_setfuncs(L, sim_funcs, 0);
}
