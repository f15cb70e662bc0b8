/*
** rodlab.stokes_at: the flow of given node loads at arbitrary points
** (kernel/stokes.h rl_stokes_at, M16-M17), for what has no sim: the flow
** around a recorded state (rodlab plot FILE flow); rodlab.self_mobility:
** one blob's own mobilities (M18).
*/
#include <math.h>
#include <stdint.h>

#include "kernel/stokes.h"
#include "lua/lrodlab.h"

static const char *const stokes_keys[] = {"points", "nodes", "forces", "torques", "mu", "eps",
                                          NULL};

/* The list of {x, y, z} at key of the options at 1, in a userdata buffer
   left on the stack; with want != SIZE_MAX, checked to hold want entries. */
static double *triples(lua_State *L, const char *fn, const char *key, size_t *n, size_t want) {
  lua_pushstring(L, key);
  lua_rawget(L, 1);
  double *v = rl_lua_check_triples(L, -1, fn, key, n);
  lua_remove(L, -2);
  if (want != SIZE_MAX && *n != want)
    luaL_error(L, "%s: '%s' has %I entries, 'nodes' %I: one per node", fn, key, (lua_Integer)*n,
               (lua_Integer)want);
  return v;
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
  rl_lua_push_triples(L, u, np);
  rl_lua_push_triples(L, w, np);
  return 2;
}

/* rodlab.self_mobility(mu, eps) -> 1/(4 pi mu eps), 5/(16 pi mu eps^3) */
static int l_self_mobility(lua_State *L) {
  const char *fn = "rodlab.self_mobility";
  const double mu = luaL_checknumber(L, 1), eps = luaL_checknumber(L, 2);
  if (!(mu > 0) || !isfinite(mu)) return luaL_error(L, "%s: 'mu' must be positive, got %f", fn, mu);
  if (!(eps > 0) || !isfinite(eps))
    return luaL_error(L, "%s: 'eps' must be positive, got %f", fn, eps);
  lua_pushnumber(L, rl_stokes_self_mobility(mu, eps));
  lua_pushnumber(L, rl_stokes_self_rotational_mobility(mu, eps));
  return 2;
}

static const luaL_Reg stokes_funcs[] = {
    {"stokes_at", l_stokes_at}, {"self_mobility", l_self_mobility}, {NULL, NULL}};

void rl_lua_open_stokes(lua_State *L) { luaL_setfuncs(L, stokes_funcs, 0); }
