/*
** rodlab.rod: construction (straight Eq. 4.1, helix Eq. 4.10, points and
** frames), moduli, intrinsic Omega(s,t), tethers and state queries.
*/
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lua/lrodlab.h"

rl_lrod *rl_lua_checklrod(lua_State *L, int idx) {
  rl_lrod *r = luaL_checkudata(L, idx, RL_ROD_MT);
  if (!r->rod) luaL_error(L, "attempt to use a closed rod");
  return r;
}

rl_rod *rl_lua_checkrod(lua_State *L, int idx) { return rl_lua_checklrod(L, idx)->rod; }

/* Read a Lua sequence of {x, y, z} (width 3) or of { {D1}, {D2}, {D3} }
   (width 9) into a buffer userdata left on the stack, so an error while
   reading leaks nothing. */
static double *read_points(lua_State *L, int idx, const char *fn, const char *key,
                           int width, size_t *n) {
  char val[80];
  lua_Integer len = (lua_Integer)lua_rawlen(L, idx);
  if (len < 2 || (size_t)len > RL_ROD_NMAX)
    luaL_error(L, "%s: '%s' needs 2..%I entries, got %I", fn, key, (lua_Integer)RL_ROD_NMAX,
               len);
  double *out = lua_newuserdatauv(L, (size_t)len * (size_t)width * sizeof *out, 0);
  int rows = width / 3;
  for (lua_Integer k = 1; k <= len; k++) {
    if (lua_rawgeti(L, idx, k) != LUA_TTABLE)
      luaL_error(L, "%s: %s[%I] must be a table, got %s", fn, key, k,
                 rl_lua_describe(L, -1, val, sizeof val));
    for (int r = 0; r < rows; r++) {
      if (rows > 1 && lua_rawgeti(L, -1, r + 1) != LUA_TTABLE)
        luaL_error(L, "%s: %s[%I][%d] must be a table {x, y, z}, got %s", fn, key, k,
                   r + 1, rl_lua_describe(L, -1, val, sizeof val));
      int t = lua_gettop(L);
      if (lua_rawlen(L, t) != 3)
        luaL_error(L, "%s: %s[%I]%s must hold 3 numbers", fn, key, k,
                   rows > 1 ? "[i]" : "");
      for (int c = 0; c < 3; c++) {
        if (lua_rawgeti(L, t, c + 1) != LUA_TNUMBER)
          luaL_error(L, "%s: %s[%I] holds %s where a number belongs", fn, key, k,
                     rl_lua_describe(L, -1, val, sizeof val));
        out[(size_t)(k - 1) * width + 3 * r + c] = lua_tonumber(L, -1);
        lua_pop(L, 1);
      }
      if (rows > 1) lua_pop(L, 1);
    }
    lua_pop(L, 1);
  }
  *n = (size_t)len;
  return out;
}

static const char *const rod_keys[] = {"n", "ds", "helix", "points", "frames", "perturb", NULL};
static const char *const helix_keys[] = {"radius", "rise", NULL};

/* A closed rod's userdata, made before its C rod so that no allocation
   error can leak that. */
static rl_lrod *push_lrod(lua_State *L) {
  rl_lrod *r = lua_newuserdatauv(L, sizeof *r, 0);
  r->rod = NULL;
  r->caller = rl_lua_caller_of(L);
  r->omega_ref = LUA_NOREF;
  r->nsims = 0;
  r->busy = 0;
  r->close_pending = 0;
  r->loads = NULL;
  r->cbs = NULL;
  r->ncbs = 0;
  luaL_setmetatable(L, RL_ROD_MT);
  return r;
}

/* rodlab.rod{ n =, ds =, [perturb =] | [helix = {radius =, rise =}] | [points =, frames =] } */
static int l_rod(lua_State *L) {
  const char *fn = "rodlab.rod";
  rl_opt_check(L, 1, fn, rod_keys);
  double ds = rl_opt_number(L, 1, fn, "ds", 0, 1);
  int has_points = rl_opt_has(L, 1, "points"), has_helix = rl_opt_has(L, 1, "helix");
  int has_perturb = rl_opt_has(L, 1, "perturb");
  if (has_points + has_helix > 1 || (has_perturb && (has_points || has_helix)))
    return luaL_error(L, "%s: give at most one of 'helix', 'points' (with 'frames') and 'perturb'", fn);
  if (rl_opt_has(L, 1, "frames") && !has_points)
    return luaL_error(L, "%s: 'frames' needs 'points'", fn);
  if (has_points && !rl_opt_has(L, 1, "frames"))
    return luaL_error(L, "%s: 'points' needs 'frames' (one {D1, D2, D3} per point)", fn);
  int has_n = rl_opt_has(L, 1, "n") || !has_points;
  size_t n = has_n ? (size_t)rl_opt_range(L, 1, fn, "n", 0, 1, 0, LUA_MAXINTEGER) : 0;
  double r = 0, h = 0, xi = 0, *x = NULL, *d = NULL;
  if (has_points) {
    size_t np, nf;
    lua_pushliteral(L, "points");
    if (lua_rawget(L, 1) != LUA_TTABLE)
      return luaL_error(L, "%s: 'points' must be a table of {x, y, z}", fn);
    x = read_points(L, lua_gettop(L), fn, "points", 3, &np);
    lua_pushliteral(L, "frames");
    if (lua_rawget(L, 1) != LUA_TTABLE)
      return luaL_error(L, "%s: 'frames' must be a table of { {D1}, {D2}, {D3} }", fn);
    d = read_points(L, lua_gettop(L), fn, "frames", 9, &nf);
    if (nf != np || (has_n && n != np))
      return luaL_error(L, "%s: %I points, %I frames%s: they must match", fn, (lua_Integer)np,
                        (lua_Integer)nf, has_n ? " and the given n" : "");
    n = np;
  } else if (has_helix) {
    const char *hfn = "rodlab.rod helix";
    lua_pushliteral(L, "helix");
    lua_rawget(L, 1);
    if (!lua_istable(L, -1)) return luaL_error(L, "%s: 'helix' must be a table {radius =, rise =}", fn);
    rl_opt_check(L, -1, hfn, helix_keys);
    r = rl_opt_number(L, -1, hfn, "radius", 0, 1);
    h = rl_opt_number(L, -1, hfn, "rise", 0, 1);
  } else {
    xi = rl_opt_number(L, 1, fn, "perturb", 0, 0);
  }
  rl_lrod *lr = push_lrod(L);
  rl_err err;
  if (has_points) lr->rod = rl_rod_new_points(n, ds, x, d, &err);
  else if (has_helix) lr->rod = rl_rod_new_helix(n, ds, r, h, &err);
  else lr->rod = rl_rod_new_straight(n, ds, xi, &err);
  if (!lr->rod || !(lr->loads = rl_loads_new(lr->rod, &err))) return rl_lua_error(L, fn, &err);
  return 1;
}

static const char *const moduli_keys[] = {"a1", "a2", "a3", "b1", "b2", "b3", NULL};

/* rod:moduli{ a1 =, a2 =, a3 =, b1 =, b2 =, b3 = } sets the given ones and
   returns the rod; rod:moduli() returns them all. */
static int r_moduli(lua_State *L) {
  rl_rod *rod = rl_lua_checkrod(L, 1);
  rl_moduli m = rl_rod_moduli(rod);
  if (lua_isnoneornil(L, 2)) {
    lua_createtable(L, 0, 6);
    for (int i = 0; i < 3; i++) {
      lua_pushnumber(L, m.a[i]);
      lua_setfield(L, -2, moduli_keys[i]);
      lua_pushnumber(L, m.b[i]);
      lua_setfield(L, -2, moduli_keys[3 + i]);
    }
    return 1;
  }
  const char *fn = "rod:moduli";
  rl_opt_check(L, 2, fn, moduli_keys);
  for (int i = 0; i < 3; i++) {
    m.a[i] = rl_opt_number(L, 2, fn, moduli_keys[i], m.a[i], 0);
    m.b[i] = rl_opt_number(L, 2, fn, moduli_keys[3 + i], m.b[i], 0);
  }
  rl_err err;
  if (rl_rod_set_moduli(rod, &m, &err)) return rl_lua_error(L, fn, &err);
  lua_settop(L, 1);
  return 1;
}

static void rod_free(lua_State *L, rl_lrod *r) {
  rl_lua_free_loads(L, r);
  rl_rod_free(r->rod);
  r->rod = NULL;
  luaL_unref(L, LUA_REGISTRYINDEX, r->omega_ref);
  r->omega_ref = LUA_NOREF;
  r->close_pending = 0;
}

/* A close asked for while the rod was held or evaluated happens once neither is. */
static void close_if_pending(lua_State *L, rl_lrod *r) {
  if (r->close_pending && r->nsims == 0 && r->busy == 0) rod_free(L, r);
}

/*
** An evaluation by one of the rod's own methods: its Omega runs in L, and a
** close asked for meanwhile (by that Omega function) waits for the end. The
** rod may be closed after end_eval.
*/
static lua_State *begin_eval(lua_State *L, rl_lrod *r) {
  r->busy++;
  return rl_lua_enter(L);
}

static void end_eval(lua_State *L, rl_lrod *r, lua_State *prev) {
  rl_lua_leave(L, prev);
  r->busy--;
  close_if_pending(L, r);
}

/* Calls the Lua Omega for every segment; run under lua_pcall. */
typedef struct omega_call {
  rl_lrod *r;
  size_t n;
  const double *s;
  double t;
  double *om;
} omega_call;

static int omega_all(lua_State *L) {
  omega_call *c = lua_touserdata(L, 1);
  lua_rawgeti(L, LUA_REGISTRYINDEX, c->r->omega_ref);
  int f = lua_gettop(L);
  for (size_t i = 0; i < c->n; i++) {
    lua_pushvalue(L, f);
    lua_pushnumber(L, c->s[i]);
    lua_pushnumber(L, c->t);
    lua_call(L, 2, 3);
    for (int k = 0; k < 3; k++) {
      int ok;
      c->om[3 * i + k] = lua_tonumberx(L, f + 1 + k, &ok);
      if (!ok || !isfinite(c->om[3 * i + k])) {
        char val[80];
        lua_Debug ar;
        lua_pushvalue(L, f);
        lua_getinfo(L, ">S", &ar);
        return luaL_error(L, "the Omega function (%s:%d) returned %s as component %d at "
                          "s = %f, t = %f: expected 3 finite numbers",
                          ar.short_src, ar.linedefined,
                          rl_lua_describe(L, f + 1 + k, val, sizeof val), k + 1, c->s[i], c->t);
      }
    }
    lua_settop(L, f);
  }
  return 0;
}

static int omega_callback(void *ctx, size_t n, const double *s, double t, double *om,
                          rl_err *err) {
  rl_lrod *r = ctx;
  lua_State *L = r->caller->L;
  if (!L) return rl_err_set(err, RL_ECALLBACK, "the Omega function was called outside a Lua call");
  if (!lua_checkstack(L, 4)) return rl_err_set(err, RL_ECALLBACK, "Lua stack overflow");
  omega_call c = {r, n, s, t, om};
  lua_pushcfunction(L, omega_all);
  lua_pushlightuserdata(L, &c);
  if (lua_pcall(L, 1, 0, 0) != LUA_OK) {
    const char *msg = lua_tostring(L, -1);
    rl_err_set(err, RL_ECALLBACK, "%s", msg ? msg : "(error object is not a string)");
    lua_pop(L, 1);
    return RL_ECALLBACK;
  }
  return RL_OK;
}

/* rod:intrinsic{O1, O2, O3} | rod:intrinsic(wave) | rod:intrinsic(function(s, t) ... end) */
static int r_intrinsic(lua_State *L) {
  rl_lrod *r = rl_lua_checklrod(L, 1);
  const char *fn = "rod:intrinsic";
  int ref = LUA_NOREF;
  rl_err err;
  if (lua_isfunction(L, 2)) {
    lua_pushvalue(L, 2);
    ref = luaL_ref(L, LUA_REGISTRYINDEX);
    rl_rod_set_omega_fn(r->rod, omega_callback, r);
  } else if (luaL_testudata(L, 2, RL_WAVE_MT)) {
    if (rl_rod_set_omega_wave(r->rod, rl_lua_checkwave(L, 2), &err))
      return rl_lua_error(L, fn, &err);
  } else if (lua_istable(L, 2)) {
    double om[3];
    rl_opt_vector(L, 2, fn, NULL, om, 3);
    if (rl_rod_set_omega_const(r->rod, om, &err)) return rl_lua_error(L, fn, &err);
  } else {
    char val[80];
    return luaL_error(L, "rod:intrinsic: expected {O1, O2, O3}, a rodlab.wave or a "
                      "function(s, t), got %s", rl_lua_describe(L, 2, val, sizeof val));
  }
  luaL_unref(L, LUA_REGISTRYINDEX, r->omega_ref);
  r->omega_ref = ref;
  lua_settop(L, 1);
  return 1;
}

/* rod:omega(s [, t]) -> O1, O2, O3: the intrinsic Omega in force */
static int r_omega(lua_State *L) {
  rl_lrod *r = rl_lua_checklrod(L, 1);
  double s = luaL_checknumber(L, 2), t = luaL_optnumber(L, 3, 0);
  double om[3];
  rl_err err;
  lua_State *prev = begin_eval(L, r);
  int rc = rl_rod_omega(r->rod, s, t, om, &err);
  end_eval(L, r, prev);
  if (rc) return rl_lua_error(L, "rod:omega", &err);
  for (int k = 0; k < 3; k++) lua_pushnumber(L, om[k]);
  return 3;
}

static const char *const tether_keys[] = {"node", "stiffness", "anchor", NULL};

/* rod:tether{ node = 1, stiffness = S, anchor = {x, y, z} } (anchor defaults
   to the node's current position) */
static int r_tether(lua_State *L) {
  const char *fn = "rod:tether";
  rl_rod *rod = rl_lua_checkrod(L, 1);
  rl_opt_check(L, 2, fn, tether_keys);
  size_t node = (size_t)rl_opt_range(L, 2, fn, "node", 0, 1, 1, (lua_Integer)rl_rod_n(rod)) - 1;
  double S = rl_opt_number(L, 2, fn, "stiffness", 0, 1);
  double anchor[3];
  if (rl_opt_has(L, 2, "anchor"))
    rl_opt_vector(L, 2, fn, "anchor", anchor, 3);
  else
    memcpy(anchor, rl_rod_positions(rod) + 3 * node, sizeof anchor);
  rl_err err;
  if (rl_rod_add_tether(rod, node, S, anchor, &err)) return rl_lua_error(L, fn, &err);
  lua_settop(L, 1);
  return 1;
}

static void push_vec(lua_State *L, const double *v) {
  lua_createtable(L, 3, 0);
  for (int c = 0; c < 3; c++) {
    lua_pushnumber(L, v[c]);
    lua_rawseti(L, -2, c + 1);
  }
}

/* rod:positions() -> { {x, y, z}, ... } for nodes 1..n */
static int r_positions(lua_State *L) {
  rl_rod *rod = rl_lua_checkrod(L, 1);
  size_t n = rl_rod_n(rod);
  const double *x = rl_rod_positions(rod);
  lua_createtable(L, (int)n, 0);
  for (size_t k = 0; k < n; k++) {
    push_vec(L, x + 3 * k);
    lua_rawseti(L, -2, (lua_Integer)k + 1);
  }
  return 1;
}

/* rod:frames() -> { { {D1}, {D2}, {D3} }, ... } */
static int r_frames(lua_State *L) {
  rl_rod *rod = rl_lua_checkrod(L, 1);
  size_t n = rl_rod_n(rod);
  const double *d = rl_rod_frames(rod);
  lua_createtable(L, (int)n, 0);
  for (size_t k = 0; k < n; k++) {
    lua_createtable(L, 3, 0);
    for (int i = 0; i < 3; i++) {
      push_vec(L, d + 9 * k + 3 * i);
      lua_rawseti(L, -2, i + 1);
    }
    lua_rawseti(L, -2, (lua_Integer)k + 1);
  }
  return 1;
}

void rl_lua_push_energy(lua_State *L, const rl_energy *e) {
  lua_createtable(L, 0, 6);
  lua_pushnumber(L, e->total);
  lua_setfield(L, -2, "total");
  lua_pushnumber(L, e->bend);
  lua_setfield(L, -2, "bend");
  lua_pushnumber(L, e->twist);
  lua_setfield(L, -2, "twist");
  lua_pushnumber(L, e->shear);
  lua_setfield(L, -2, "shear");
  lua_pushnumber(L, e->stretch);
  lua_setfield(L, -2, "stretch");
  lua_pushnumber(L, e->tether);
  lua_setfield(L, -2, "tether");
}

/* s (arc length of each half point), kappa = sqrt(k1^2 + k2^2) and the
   strain vectors {k1, k2, k3} of n frames at spacing ds, pushed. */
static int push_strains(lua_State *L, size_t n, double ds, const double *frames) {
  double *kap = lua_newuserdatauv(L, 3 * (n - 1) * sizeof *kap, 0);
  rl_frames_strains(n, ds, frames, kap);
  lua_createtable(L, (int)(n - 1), 0);
  lua_createtable(L, (int)(n - 1), 0);
  lua_createtable(L, (int)(n - 1), 0);
  for (size_t k = 0; k + 1 < n; k++) {
    const double *v = kap + 3 * k;
    lua_pushnumber(L, ((double)k + 0.5) * ds);
    lua_rawseti(L, -4, (lua_Integer)k + 1);
    lua_pushnumber(L, sqrt(v[0] * v[0] + v[1] * v[1]));
    lua_rawseti(L, -3, (lua_Integer)k + 1);
    push_vec(L, v);
    lua_rawseti(L, -2, (lua_Integer)k + 1);
  }
  return 3;
}

/* rod:strains() -> s, kappa, { {k1, k2, k3}, ... }: the bending and twist
   strains of each segment before Omega is taken off */
static int r_strains(lua_State *L) {
  rl_rod *rod = rl_lua_checkrod(L, 1);
  return push_strains(L, rl_rod_n(rod), rl_rod_ds(rod), rl_rod_frames(rod));
}

/* rodlab.strains(frames, ds) -> the same for frames { { {D1}, {D2}, {D3} }, ... }
   (from rod:frames() or an output file) */
static int l_strains(lua_State *L) {
  const char *fn = "rodlab.strains";
  luaL_checktype(L, 1, LUA_TTABLE);
  double ds = luaL_checknumber(L, 2);
  if (!(ds > 0) || !isfinite(ds))
    return luaL_error(L, "%s: 'ds' must be a positive number, got %f", fn, ds);
  size_t n;
  const double *d = read_points(L, 1, fn, "frames", 9, &n);
  return push_strains(L, n, ds, d);
}

/* rod:energy([t]) -> { total, bend, twist, shear, stretch, tether } of this
   rod alone (energy units: 10 fJ for thesis numbers), Omega taken at time t
   (default 0) */
static int r_energy(lua_State *L) {
  rl_lrod *r = rl_lua_checklrod(L, 1);
  double t = luaL_optnumber(L, 2, 0);
  size_t n = rl_rod_n(r->rod);
  double *gm = lua_newuserdatauv(L, 6 * n * sizeof *gm, 0);
  rl_energy e;
  rl_err err;
  lua_State *prev = begin_eval(L, r);
  int rc = rl_rod_forces(r->rod, t, gm, gm + 3 * n, &e, &err);
  end_eval(L, r, prev);
  if (rc) return rl_lua_error(L, "rod:energy", &err);
  rl_lua_push_energy(L, &e);
  return 1;
}

/* rod:segment_energy([t]) -> { {bend =, twist =, shear =, stretch =}, ... }
   per segment k (nodes k, k+1) */
static int r_segment_energy(lua_State *L) {
  rl_lrod *r = rl_lua_checklrod(L, 1);
  double t = luaL_optnumber(L, 2, 0);
  size_t ns = rl_rod_n(r->rod) - 1;
  double *es = lua_newuserdatauv(L, 4 * ns * sizeof *es, 0);
  rl_err err;
  lua_State *prev = begin_eval(L, r);
  int rc = rl_rod_segment_energy(r->rod, t, es, &err);
  end_eval(L, r, prev);
  if (rc) return rl_lua_error(L, "rod:segment_energy", &err);
  static const char *const names[] = {"bend", "twist", "shear", "stretch"};
  lua_createtable(L, (int)ns, 0);
  for (size_t k = 0; k < ns; k++) {
    lua_createtable(L, 0, 4);
    for (int i = 0; i < 4; i++) {
      lua_pushnumber(L, es[4 * k + i]);
      lua_setfield(L, -2, names[i]);
    }
    lua_rawseti(L, -2, (lua_Integer)k + 1);
  }
  return 1;
}

/* rod:tethers() -> { {node =, stiffness =, anchor = {x,y,z}}, ... } */
static int r_tethers(lua_State *L) {
  rl_rod *rod = rl_lua_checkrod(L, 1);
  size_t nt = rl_rod_ntethers(rod);
  lua_createtable(L, (int)nt, 0);
  for (size_t i = 0; i < nt; i++) {
    const rl_tether *t = rl_rod_tether(rod, i);
    lua_createtable(L, 0, 3);
    lua_pushinteger(L, (lua_Integer)t->node + 1);
    lua_setfield(L, -2, "node");
    lua_pushnumber(L, t->stiffness);
    lua_setfield(L, -2, "stiffness");
    push_vec(L, t->anchor);
    lua_setfield(L, -2, "anchor");
    lua_rawseti(L, -2, (lua_Integer)i + 1);
  }
  return 1;
}

/* rod:close(), __gc and __close: a rod that a sim holds is freed when the last such
   sim lets go of it (rl_lua_release_rod), one that its own Omega function
   closes when that evaluation ends. */
static int r_close(lua_State *L) {
  rl_lrod *r = luaL_checkudata(L, 1, RL_ROD_MT);
  if (!r->rod) return 0;
  r->close_pending = 1;
  close_if_pending(L, r);
  return 0;
}

void rl_lua_release_rod(lua_State *L, int idx) {
  rl_lrod *r = luaL_checkudata(L, idx, RL_ROD_MT);
  if (r->nsims > 0) r->nsims--;
  close_if_pending(L, r);
}

static int r_tostring(lua_State *L) {
  rl_lrod *r = luaL_checkudata(L, 1, RL_ROD_MT);
  if (!r->rod) {
    lua_pushliteral(L, "rodlab.rod (closed)");
    return 1;
  }
  rl_rod *rod = r->rod;
  const char *omega = "Omega = Lua function";
  char buf[160];
  const double *c = rl_rod_omega_const(rod);
  const rl_wave *w = rl_rod_wave(rod);
  if (c) {
    snprintf(buf, sizeof buf, "Omega = (%.6g, %.6g, %.6g)", c[0], c[1], c[2]);
    omega = buf;
  } else if (w) {
    snprintf(buf, sizeof buf, "Omega = helical wave (kappa %.6g/%.6g, tau %.6g, sigma %.6g)",
             w->kappa1, w->kappa2, w->tau, w->sigma);
    omega = buf;
  }
  lua_pushfstring(L, "rodlab.rod: %I nodes, ds = %f, %s, %I tether(s)",
                  (lua_Integer)rl_rod_n(rod), rl_rod_ds(rod), omega,
                  (lua_Integer)rl_rod_ntethers(rod));
  return 1;
}

static const luaL_Reg rod_methods[] = {
  {"moduli", r_moduli},
  {"intrinsic", r_intrinsic},
  {"omega", r_omega},
  {"tether", r_tether},
  {"tethers", r_tethers},
  {"positions", r_positions},
  {"frames", r_frames},
  {"energy", r_energy},
  {"segment_energy", r_segment_energy},
  {"strains", r_strains},
  {"clamp", rl_lua_rod_clamp},
  {"clamps", rl_lua_rod_clamps},
  {"force", rl_lua_rod_force},
  {"torque", rl_lua_rod_torque},
  {"loads", rl_lua_rod_loads},
  {"close", r_close},
  {NULL, NULL}
};

/* rod.n, rod.ds, rod.length; anything else from the methods */
static int r_index(lua_State *L) {
  rl_lrod *r = luaL_checkudata(L, 1, RL_ROD_MT);
  const char *k = luaL_checkstring(L, 2);
  if (r->rod) {
    if (strcmp(k, "n") == 0) {
      lua_pushinteger(L, (lua_Integer)rl_rod_n(r->rod));
      return 1;
    }
    if (strcmp(k, "ds") == 0) {
      lua_pushnumber(L, rl_rod_ds(r->rod));
      return 1;
    }
    if (strcmp(k, "length") == 0) {
      lua_pushnumber(L, rl_rod_ds(r->rod) * (double)(rl_rod_n(r->rod) - 1));
      return 1;
    }
  }
  lua_getfield(L, lua_upvalueindex(1), k);
  return 1;
}

static const luaL_Reg rod_metamethods[] = {
  {"__gc", r_close},
  {"__close", r_close},
  {"__tostring", r_tostring},
  {NULL, NULL}
};

void rl_lua_open_rod(lua_State *L) {
  luaL_newmetatable(L, RL_ROD_MT);
  luaL_setfuncs(L, rod_metamethods, 0);
  luaL_newlibtable(L, rod_methods);
  luaL_setfuncs(L, rod_methods, 0);
  lua_pushcclosure(L, r_index, 1);
  lua_setfield(L, -2, "__index");
  lua_pop(L, 1);
  lua_pushcfunction(L, l_rod);
  lua_setfield(L, -2, "rod");
  lua_pushcfunction(L, l_strains);
  lua_setfield(L, -2, "strains");
}
