/*
** rodlab.stokes_at: the flow of given node loads at arbitrary points
** (kernel/stokes.h rl_stokes_at, M16-M17), for what has no sim: the flow
** around a recorded state (rodlab plot FILE flow).
*/
#include <math.h>
#include <stdint.h>

#include "kernel/stokes.h"
#include "lua/lrodlab.h"

static const char *const stokes_keys[] = {"points", "nodes", "forces", "torques", "mu", "eps",
                                          NULL};

/* The list of {x, y, z} at key of the options at 1 into a new userdata
   buffer (left on the stack); its length in *n, or checked to be want. */
static double *triples(lua_State *L, const char *fn, const char *key, size_t *n, size_t want) {
  char val[80];
  lua_pushstring(L, key);
  if (lua_rawget(L, 1) != LUA_TTABLE)
    luaL_error(L, "%s: '%s' must be a list of {x, y, z}, got %s", fn, key,
               rl_lua_describe(L, -1, val, sizeof val));
  int list = lua_gettop(L);
  size_t len = lua_rawlen(L, list);
  if (len > ((size_t)1 << 24)) luaL_error(L, "%s: '%s': %I entries are too many", fn, key, (lua_Integer)len);
  if (want != SIZE_MAX && len != want)
    luaL_error(L, "%s: '%s' has %I entries, 'nodes' %I: one per node", fn, key, (lua_Integer)len,
               (lua_Integer)want);
  double *v = lua_newuserdatauv(L, (3 * len + 1) * sizeof *v, 0);
  for (size_t i = 0; i < len; i++) {
    int ok = lua_rawgeti(L, list, (lua_Integer)i + 1) == LUA_TTABLE && lua_rawlen(L, -1) == 3;
    for (int c = 0; ok && c < 3; c++) {
      ok = lua_rawgeti(L, -1, c + 1) == LUA_TNUMBER && isfinite(lua_tonumber(L, -1));
      v[3 * i + c] = lua_tonumber(L, -1);
      lua_pop(L, 1);
    }
    if (!ok)
      luaL_error(L, "%s: %s[%I] must be {x, y, z}, three finite numbers, got %s", fn, key,
                 (lua_Integer)i + 1, rl_lua_describe(L, -1, val, sizeof val));
    lua_pop(L, 1);
  }
  lua_remove(L, list);
  *n = len;
  return v;
}

static void push_triples(lua_State *L, const double *v, size_t n) {
  lua_createtable(L, (int)(n < INT32_MAX ? n : 0), 0);
  for (size_t k = 0; k < n; k++) {
    lua_createtable(L, 3, 0);
    for (int c = 0; c < 3; c++) {
      lua_pushnumber(L, v[3 * k + c]);
      lua_rawseti(L, -2, c + 1);
    }
    lua_rawseti(L, -2, (lua_Integer)k + 1);
  }
}

/* rodlab.stokes_at{ points =, nodes =, forces =, torques =, mu =, eps = } -> u, omega */
static int l_stokes_at(lua_State *L) {
  const char *fn = "rodlab.stokes_at";
  luaL_checktype(L, 1, LUA_TTABLE);
  rl_opt_check(L, 1, fn, stokes_keys);
  const double mu = rl_opt_number(L, 1, fn, "mu", 0, 1);
  const double eps = rl_opt_number(L, 1, fn, "eps", 0, 1);
  if (!(mu > 0) || !isfinite(mu)) return luaL_error(L, "%s: 'mu' must be positive, got %f", fn, mu);
  if (!(eps > 0) || !isfinite(eps))
    return luaL_error(L, "%s: 'eps' must be positive, got %f", fn, eps);
  size_t np, nn, nf, nt;
  const double *p = triples(L, fn, "points", &np, SIZE_MAX);
  const double *x = triples(L, fn, "nodes", &nn, SIZE_MAX);
  const double *g = triples(L, fn, "forces", &nf, nn);
  const double *m = triples(L, fn, "torques", &nt, nn);
  double *u = lua_newuserdatauv(L, (6 * np + 1) * sizeof *u, 0), *w = u + 3 * np;
  for (size_t i = 0; i < np; i++) rl_stokes_at(p + 3 * i, nn, x, g, m, eps, mu, u + 3 * i, w + 3 * i);
  push_triples(L, u, np);
  push_triples(L, w, np);
  return 2;
}

static const luaL_Reg stokes_funcs[] = {{"stokes_at", l_stokes_at}, {NULL, NULL}};

void rl_lua_open_stokes(lua_State *L) { luaL_setfuncs(L, stokes_funcs, 0); }
