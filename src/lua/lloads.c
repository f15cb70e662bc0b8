/*
** rod:clamp, rod:force, rod:torque, rod:clamps, rod:loads: what acts on a
** rod from outside (rod/loads.h); Lua functions as loads and motor values.
*/
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lua/lrodlab.h"

/* A Lua function a load or a motor calls, and the rod whose state runs it. */
struct rl_lua_cb {
  rl_lrod *r;
  int ref;
};

/* Keep the function at idx for rod r; raises on no memory. */
static struct rl_lua_cb *keep_function(lua_State *L, rl_lrod *r, int idx) {
  struct rl_lua_cb **a = realloc(r->cbs, (r->ncbs + 1) * sizeof *a);
  if (!a) luaL_error(L, "no memory for a load function");
  r->cbs = a;
  struct rl_lua_cb *cb = malloc(sizeof *cb);
  if (!cb) luaL_error(L, "no memory for a load function");
  lua_pushvalue(L, idx);
  cb->r = r;
  cb->ref = luaL_ref(L, LUA_REGISTRYINDEX);
  r->cbs[r->ncbs++] = cb;
  return cb;
}

void rl_lua_free_loads(lua_State *L, rl_lrod *r) {
  for (size_t i = 0; i < r->ncbs; i++) {
    luaL_unref(L, LUA_REGISTRYINDEX, r->cbs[i]->ref);
    free(r->cbs[i]);
  }
  free(r->cbs);
  r->cbs = NULL;
  r->ncbs = 0;
  rl_loads_free(r->loads);
  r->loads = NULL;
}

/* Forwards a failed pcall's message into err. */
static int pcall_error(lua_State *L, rl_err *err) {
  const char *msg = lua_tostring(L, -1);
  rl_err_set(err, RL_ECALLBACK, "%s", msg ? msg : "(error object is not a string)");
  lua_pop(L, 1);
  return RL_ECALLBACK;
}

/* Calls a load function at every node; run under lua_pcall. */
typedef struct load_call {
  struct rl_lua_cb *cb;
  size_t n;
  const double *x;
  double t;
  double *out;
} load_call;

static int load_all(lua_State *L) {
  load_call *c = lua_touserdata(L, 1);
  lua_rawgeti(L, LUA_REGISTRYINDEX, c->cb->ref);
  int f = lua_gettop(L);
  for (size_t k = 0; k < c->n; k++) {
    lua_pushvalue(L, f);
    lua_pushinteger(L, (lua_Integer)k + 1);
    lua_createtable(L, 3, 0);
    for (int i = 0; i < 3; i++) {
      lua_pushnumber(L, c->x[3 * k + i]);
      lua_rawseti(L, -2, i + 1);
    }
    lua_pushnumber(L, c->t);
    lua_call(L, 3, LUA_MULTRET);
    int nret = lua_gettop(L) - f;
    if (nret != 0 && nret != 3) {
      lua_Debug ar;
      lua_pushvalue(L, f);
      lua_getinfo(L, ">S", &ar);
      return luaL_error(L, "the load function (%s:%d) returned %d values at node %d, t = %f: "
                        "expected 3 numbers, or none for no load", ar.short_src, ar.linedefined,
                        nret, (int)k + 1, c->t);
    }
    for (int i = 0; i < nret; i++) {
      int ok;
      double v = lua_tonumberx(L, f + 1 + i, &ok);
      if (!ok || !isfinite(v)) {
        char val[80];
        lua_Debug ar;
        lua_pushvalue(L, f);
        lua_getinfo(L, ">S", &ar);
        return luaL_error(L, "the load function (%s:%d) returned %s as component %d at node "
                          "%d, t = %f: expected finite numbers", ar.short_src, ar.linedefined,
                          rl_lua_describe(L, f + 1 + i, val, sizeof val), i + 1, (int)k + 1, c->t);
      }
      c->out[3 * k + (size_t)i] = v;
    }
    lua_settop(L, f);
  }
  return 0;
}

static int load_callback(void *ctx, size_t n, const double *x, double t, double *out,
                         rl_err *err) {
  struct rl_lua_cb *cb = ctx;
  lua_State *L = cb->r->caller->L;
  if (!L) return rl_err_set(err, RL_ECALLBACK, "a load function was called outside a Lua call");
  if (!lua_checkstack(L, 8)) return rl_err_set(err, RL_ECALLBACK, "Lua stack overflow");
  load_call c = {cb, n, x, t, out};
  lua_pushcfunction(L, load_all);
  lua_pushlightuserdata(L, &c);
  return lua_pcall(L, 1, 0, 0) == LUA_OK ? RL_OK : pcall_error(L, err);
}

static int motor_callback(void *ctx, double t, double *value, rl_err *err) {
  struct rl_lua_cb *cb = ctx;
  lua_State *L = cb->r->caller->L;
  if (!L) return rl_err_set(err, RL_ECALLBACK, "a motor function was called outside a Lua call");
  if (!lua_checkstack(L, 3)) return rl_err_set(err, RL_ECALLBACK, "Lua stack overflow");
  lua_rawgeti(L, LUA_REGISTRYINDEX, cb->ref);
  lua_pushnumber(L, t);
  if (lua_pcall(L, 1, 1, 0) != LUA_OK) return pcall_error(L, err);
  int ok;
  *value = lua_tonumberx(L, -1, &ok);
  if (!ok) {
    char val[80];
    rl_err_set(err, RL_ECALLBACK, "the motor function returned %s at t = %g s: expected a number",
               rl_lua_describe(L, -1, val, sizeof val), t);
    lua_pop(L, 1);
    return RL_ECALLBACK;
  }
  lua_pop(L, 1);
  return RL_OK;
}

/* rod:force(F [, node]) / rod:torque(T [, node]): F = {x, y, z} or
   function(node, position, t) -> x, y, z (or nothing). */
static int add_load(lua_State *L, rl_load_kind kind, const char *fn) {
  rl_lrod *r = rl_lua_checklrod(L, 1);
  rl_load ld = {kind, RL_EVERY_NODE, {0, 0, 0}, NULL, NULL};
  if (!lua_isnoneornil(L, 3))
    ld.node = (size_t)rl_lua_checkrange(L, 3, fn, "the node", 1, 1, (lua_Integer)rl_rod_n(r->rod)) - 1;
  if (lua_isfunction(L, 2)) {
    ld.fn = load_callback;
    ld.ctx = keep_function(L, r, 2);
  } else if (lua_istable(L, 2)) {
    rl_opt_vector(L, 2, fn, NULL, ld.value, 3);
  } else {
    char val[80];
    return luaL_error(L, "%s: expected {x, y, z} or a function(node, position, t), got %s", fn,
                      rl_lua_describe(L, 2, val, sizeof val));
  }
  rl_err err;
  if (rl_loads_add(r->loads, &ld, &err)) return rl_lua_error(L, fn, &err);
  lua_settop(L, 1);
  return 1;
}

int rl_lua_rod_force(lua_State *L) { return add_load(L, RL_LOAD_FORCE, "rod:force"); }
int rl_lua_rod_torque(lua_State *L) { return add_load(L, RL_LOAD_TORQUE, "rod:torque"); }

static const char *const clamp_keys[] = {"node", "position", "frame", "rotate", "torque", NULL};
static const char *const rotate_keys[] = {"axis", "rate", NULL};
static const char *const torque_keys[] = {"axis", "value", NULL};

/* A motor table at idx: { axis =, rate|value = number | function(t) }. */
static void read_motor(lua_State *L, rl_lrod *r, int idx, rl_clamp *c, rl_motor_kind kind) {
  const char *fn = kind == RL_MOTOR_RATE ? "rod:clamp rotate" : "rod:clamp torque";
  const char *key = kind == RL_MOTOR_RATE ? "rate" : "value";
  char val[80];
  if (!lua_istable(L, idx))
    luaL_error(L, "%s: expected { axis = {x, y, z}, %s = ... }, got %s", fn, key,
               rl_lua_describe(L, idx, val, sizeof val));
  rl_opt_check(L, idx, fn, kind == RL_MOTOR_RATE ? rotate_keys : torque_keys);
  c->motor = kind;
  rl_opt_vector(L, idx, fn, "axis", c->axis, 3);
  lua_pushstring(L, key);
  int t = lua_rawget(L, idx);
  if (t == LUA_TFUNCTION) {
    c->fn = motor_callback;
    c->ctx = keep_function(L, r, lua_gettop(L));
  } else if (t == LUA_TNUMBER) {
    c->value = lua_tonumber(L, -1);
  } else {
    luaL_error(L, "%s: '%s' must be a number or a function(t), got %s", fn, key,
               rl_lua_describe(L, -1, val, sizeof val));
  }
  lua_pop(L, 1);
}

/* rod:clamp{ node = K [, position = {x,y,z}] [, frame = {{D1},{D2},{D3}}]
              [, rotate = { axis =, rate = } | torque = { axis =, value = }] } -> rod */
int rl_lua_rod_clamp(lua_State *L) {
  const char *fn = "rod:clamp";
  rl_lrod *r = rl_lua_checklrod(L, 1);
  rl_opt_check(L, 2, fn, clamp_keys);
  size_t node = (size_t)rl_opt_range(L, 2, fn, "node", 0, 1, 1, (lua_Integer)rl_rod_n(r->rod)) - 1;
  rl_clamp c;
  rl_clamp_init(&c, r->rod, node);
  if (rl_opt_has(L, 2, "position")) rl_opt_vector(L, 2, fn, "position", c.position, 3);
  if (rl_opt_has(L, 2, "frame")) {
    lua_pushliteral(L, "frame");
    char val[80];
    if (lua_rawget(L, 2) != LUA_TTABLE || lua_rawlen(L, -1) != 3)
      return luaL_error(L, "%s: 'frame' must be { {D1}, {D2}, {D3} }, got %s", fn,
                        rl_lua_describe(L, -1, val, sizeof val));
    for (int i = 0; i < 3; i++) {
      lua_rawgeti(L, -1, i + 1);
      rl_opt_vector(L, lua_gettop(L), "rod:clamp frame", NULL, c.frame + 3 * i, 3);
      lua_pop(L, 1);
    }
    lua_pop(L, 1);
  }
  if (rl_opt_has(L, 2, "rotate") && rl_opt_has(L, 2, "torque"))
    return luaL_error(L, "%s: give 'rotate' or 'torque', not both", fn);
  for (int k = 0; k < 2; k++) {
    const char *key = k ? "torque" : "rotate";
    lua_pushstring(L, key);
    if (lua_rawget(L, 2) != LUA_TNIL)
      read_motor(L, r, lua_gettop(L), &c, k ? RL_MOTOR_TORQUE : RL_MOTOR_RATE);
    lua_pop(L, 1);
  }
  rl_err err;
  if (rl_loads_clamp(r->loads, &c, &err)) return rl_lua_error(L, fn, &err);
  lua_settop(L, 1);
  return 1;
}

static void push_vec3(lua_State *L, const double *v) {
  lua_createtable(L, 3, 0);
  for (int c = 0; c < 3; c++) {
    lua_pushnumber(L, v[c]);
    lua_rawseti(L, -2, c + 1);
  }
}

/* rod:clamps() -> { { node =, position =, frame =, motor = "rate"|"torque"|nil,
   axis =, value = (nil for a function) }, ... } */
int rl_lua_rod_clamps(lua_State *L) {
  rl_lrod *r = rl_lua_checklrod(L, 1);
  size_t nc = rl_loads_nclamps(r->loads);
  lua_createtable(L, (int)nc, 0);
  for (size_t i = 0; i < nc; i++) {
    const rl_clamp *c = rl_loads_clamp_get(r->loads, i);
    lua_createtable(L, 0, 6);
    lua_pushinteger(L, (lua_Integer)c->node + 1);
    lua_setfield(L, -2, "node");
    push_vec3(L, c->position);
    lua_setfield(L, -2, "position");
    lua_createtable(L, 3, 0);
    for (int k = 0; k < 3; k++) {
      push_vec3(L, c->frame + 3 * k);
      lua_rawseti(L, -2, k + 1);
    }
    lua_setfield(L, -2, "frame");
    if (c->motor != RL_MOTOR_NONE) {
      lua_pushstring(L, c->motor == RL_MOTOR_RATE ? "rate" : "torque");
      lua_setfield(L, -2, "motor");
      push_vec3(L, c->axis);
      lua_setfield(L, -2, "axis");
      if (!c->fn) {
        lua_pushnumber(L, c->value);
        lua_setfield(L, -2, "value");
      }
    }
    lua_rawseti(L, -2, (lua_Integer)i + 1);
  }
  return 1;
}

/* rod:loads() -> { { kind = "force"|"torque", node = K (nil: every node),
   value = {x,y,z} (nil for a function) }, ... } */
int rl_lua_rod_loads(lua_State *L) {
  rl_lrod *r = rl_lua_checklrod(L, 1);
  size_t nl = rl_loads_count(r->loads);
  lua_createtable(L, (int)nl, 0);
  for (size_t i = 0; i < nl; i++) {
    const rl_load *ld = rl_loads_get(r->loads, i);
    lua_createtable(L, 0, 3);
    lua_pushstring(L, ld->kind == RL_LOAD_FORCE ? "force" : "torque");
    lua_setfield(L, -2, "kind");
    if (ld->node != RL_EVERY_NODE) {
      lua_pushinteger(L, (lua_Integer)ld->node + 1);
      lua_setfield(L, -2, "node");
    }
    if (!ld->fn) {
      push_vec3(L, ld->value);
      lua_setfield(L, -2, "value");
    }
    lua_rawseti(L, -2, (lua_Integer)i + 1);
  }
  return 1;
}
