/*
** rodlab.write_table: a table of columns as an HDF5 file (io/h5table.h).
*/
#include <string.h>

#include "io/h5table.h"
#include "lua/lrodlab.h"

static const char *const column_keys[] = {"name", "values", "type", NULL};
static const char *const type_names[] = {"integer", "number", "string", NULL};

/* The type of column c's values at the top of the stack: its 'type' if
   given, else the one every value has (integers that are all integers). */
static rl_col_type column_type(lua_State *L, int col, int values, size_t n, const char *name) {
  const char *fn = "rodlab.write_table";
  const char *given = rl_opt_string(L, col, fn, "type", NULL, 0);
  int t = -1;
  if (given) {
    for (int k = 0; type_names[k]; k++)
      if (strcmp(given, type_names[k]) == 0) t = k;
    if (t < 0)
      luaL_error(L, "%s: column '%s': 'type' must be integer, number or string, got '%s'", fn,
                 name, given);
  }
  for (size_t i = 1; i <= n; i++) {
    int vt = lua_rawgeti(L, values, (lua_Integer)i);
    int k = vt == LUA_TSTRING ? RL_COL_STRING
          : vt != LUA_TNUMBER ? -1
          : lua_isinteger(L, -1) ? RL_COL_INTEGER : RL_COL_NUMBER;
    if (k < 0 || (given && (k == RL_COL_STRING) != (t == RL_COL_STRING))) {
      char val[80];
      luaL_error(L, "%s: column '%s' value %I: %s is not %s", fn, name, (lua_Integer)i,
                 rl_lua_describe(L, -1, val, sizeof val),
                 t == RL_COL_STRING ? "a string" : "a number");
    }
    lua_pop(L, 1);
    if (given) continue;
    if (t < 0) t = k;
    else if ((t == RL_COL_STRING) != (k == RL_COL_STRING)) {
      luaL_error(L, "%s: column '%s' mixes numbers and strings (value %I)", fn, name,
                 (lua_Integer)i);
    } else if (t != k) {
      t = RL_COL_NUMBER; /* integers and floats: numbers */
    }
  }
  return t < 0 ? RL_COL_NUMBER : (rl_col_type)t;
}

/* rodlab.write_table(path, { { name =, values = { ... } [, type =] }, ... } [, attrs])
   -> true; raises on failure */
static int l_write_table(lua_State *L) {
  const char *fn = "rodlab.write_table";
  const char *path = rl_lua_check_path(L, 1, fn);
  luaL_checktype(L, 2, LUA_TTABLE);
  int hasattrs = !lua_isnoneornil(L, 3);
  if (hasattrs) luaL_checktype(L, 3, LUA_TTABLE);
  size_t ncols = lua_rawlen(L, 2);
  rl_column *cols = lua_newuserdatauv(L, (ncols ? ncols : 1) * sizeof *cols, 0);
  lua_newtable(L); /* anchors the columns' buffers */
  int anchor = lua_gettop(L);
  size_t nrows = 0;
  for (size_t c = 0; c < ncols; c++) {
    if (lua_rawgeti(L, 2, (lua_Integer)c + 1) != LUA_TTABLE)
      return luaL_error(L, "%s: column %I must be a table { name =, values = }", fn,
                        (lua_Integer)c + 1);
    int col = lua_gettop(L);
    rl_opt_check(L, col, fn, column_keys);
    cols[c].name = rl_opt_string(L, col, fn, "name", NULL, 1);
    lua_pushliteral(L, "values");
    if (lua_rawget(L, col) != LUA_TTABLE)
      return luaL_error(L, "%s: column '%s' needs 'values', a table", fn, cols[c].name);
    int values = lua_gettop(L);
    size_t n = lua_rawlen(L, values);
    if (c == 0) nrows = n;
    if (n != nrows)
      return luaL_error(L, "%s: column '%s' has %I values, column '%s' %I", fn, cols[c].name,
                        (lua_Integer)n, cols[0].name, (lua_Integer)nrows);
    cols[c].type = column_type(L, col, values, n, cols[c].name);
    size_t esz = cols[c].type == RL_COL_STRING ? sizeof(char *) : sizeof(double);
    void *buf = lua_newuserdatauv(L, (n ? n : 1) * esz, 0);
    lua_rawseti(L, anchor, (lua_Integer)c + 1);
    for (size_t i = 0; i < n; i++) {
      lua_rawgeti(L, values, (lua_Integer)i + 1);
      if (cols[c].type == RL_COL_STRING)
        ((const char **)buf)[i] = lua_tostring(L, -1); /* anchored by values */
      else if (cols[c].type == RL_COL_INTEGER)
        ((long long *)buf)[i] = (long long)lua_tointeger(L, -1);
      else
        ((double *)buf)[i] = lua_tonumber(L, -1);
      lua_pop(L, 1);
    }
    cols[c].integers = buf;
    cols[c].numbers = buf;
    cols[c].strings = buf;
    lua_pop(L, 2); /* values, column (still referenced by the argument) */
  }
  size_t nattrs = 0;
  if (hasattrs) {
    lua_pushnil(L);
    while (lua_next(L, 3)) {
      lua_pop(L, 1);
      nattrs++;
    }
  }
  const char **names = lua_newuserdatauv(L, (nattrs ? nattrs : 1) * sizeof *names, 0);
  const char **vals = lua_newuserdatauv(L, (nattrs ? nattrs : 1) * sizeof *vals, 0);
  lua_newtable(L); /* anchors the values' string forms */
  int keep = lua_gettop(L);
  size_t i = 0;
  if (hasattrs) {
    lua_pushnil(L);
    while (lua_next(L, 3)) {
      char val[80];
      if (lua_type(L, -2) != LUA_TSTRING ||
          (lua_type(L, -1) != LUA_TSTRING && lua_type(L, -1) != LUA_TNUMBER))
        return luaL_error(L, "%s: attributes must be name = string or number, got %s", fn,
                          rl_lua_describe(L, -1, val, sizeof val));
      names[i] = lua_tostring(L, -2);
      vals[i] = luaL_tolstring(L, -1, NULL);
      lua_rawseti(L, keep, (lua_Integer)i + 1);
      lua_pop(L, 1);
      i++;
    }
  }
  for (size_t a = 1; a < nattrs; a++) /* in name order: the same table, the same bytes */
    for (size_t b = a; b > 0 && strcmp(names[b - 1], names[b]) > 0; b--) {
      const char *n = names[b], *v = vals[b];
      names[b] = names[b - 1], vals[b] = vals[b - 1];
      names[b - 1] = n, vals[b - 1] = v;
    }
  rl_err err;
  if (rl_h5_table_write(path, nrows, ncols, cols, nattrs, names, vals, &err))
    return rl_lua_error(L, fn, &err);
  lua_pushboolean(L, 1);
  return 1;
}

static const luaL_Reg table_funcs[] = {
  {"write_table", l_write_table},
  {NULL, NULL}
};

void rl_lua_open_table(lua_State *L) { luaL_setfuncs(L, table_funcs, 0); }
