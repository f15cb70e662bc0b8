/*
** rodlab.open: reading output files back from Lua (docs/output.md).
** Buffers are Lua userdata or Lua buffers, so an error raised while
** building a result leaks nothing.
*/
#include <limits.h>
#include <string.h>

#include "io/h5lock.h"
#include "io/h5read.h"
#include "lua/lrodlab.h"

typedef struct lh5 {
  rl_h5file *f; /* NULL once closed */
} lh5;

static lh5 *check_h5(lua_State *L, int idx) {
  return luaL_checkudata(L, idx, RL_H5_MT);
}

static rl_h5file *check_open(lua_State *L, const char *fn) {
  lh5 *h = check_h5(L, 1);
  if (!h->f) luaL_error(L, "%s: the file is closed", fn);
  return h->f;
}

/* The string argument arg (or def if absent), without NUL bytes: HDF5 would
   read a shorter name than the one given. */
static const char *check_name(lua_State *L, int arg, const char *fn, const char *def) {
  if (def && lua_isnoneornil(L, arg)) return def;
  size_t len;
  const char *s = luaL_checklstring(L, arg, &len);
  if (strlen(s) != len) luaL_error(L, "%s: the name '%s...' holds a NUL byte", fn, s);
  return s;
}

/* A size hint for lua_createtable; the table grows past it if need be. */
static int hint(size_t n) { return n < INT_MAX ? (int)n : 0; }

/* rodlab.open(path) -> file */
static int l_open(lua_State *L) {
  const char *path = check_name(L, 1, "rodlab.open", NULL);
  lh5 *h = lua_newuserdatauv(L, sizeof *h, 0);
  h->f = NULL;
  luaL_setmetatable(L, RL_H5_MT);
  rl_err err;
  h->f = rl_h5file_open(path, &err);
  if (!h->f) return luaL_error(L, "rodlab.open: %s", err.msg);
  return 1;
}

/* The names of a group's members (kinds != NULL) or of an object's
   attributes, in one pass (rl_h5file_member_names): pushes a list of them
   and, for members, a table name -> kind. */
static void push_names(lua_State *L, const char *fn, rl_h5file *f, const char *obj,
                       int members) {
  static const char *const kinds[] = {"group", "dataset", "other"};
  rl_err err;
  size_t n, total;
  int rc = members ? rl_h5file_member_names(f, obj, NULL, 0, NULL, NULL, 0, &n, &total, &err)
                   : rl_h5file_attr_names(f, obj, NULL, 0, NULL, 0, &n, &total, &err);
  if (rc < 0) luaL_error(L, "%s: %s", fn, err.msg);
  if (n > INT_MAX) luaL_error(L, "%s: '%s' has too many names for a Lua table", fn, obj);
  char *text = lua_newuserdatauv(L, total + 1, 0);
  size_t *ends = lua_newuserdatauv(L, (n + 1) * sizeof *ends, 0);
  int *kind = members ? lua_newuserdatauv(L, (n + 1) * sizeof *kind, 0) : NULL;
  const size_t cap_n = n, cap_text = total;
  rc = members ? rl_h5file_member_names(f, obj, text, cap_text, ends, kind, cap_n, &n, &total, &err)
               : rl_h5file_attr_names(f, obj, text, cap_text, ends, cap_n, &n, &total, &err);
  if (rc < 0) luaL_error(L, "%s: %s", fn, err.msg);
  lua_createtable(L, (int)n, 0);
  if (members) lua_createtable(L, 0, (int)n);
  for (size_t i = 0, start = 0; i < n; start = ends[i], i++) {
    lua_pushlstring(L, text + start, ends[i] - start);
    if (members) {
      lua_pushvalue(L, -1);
      lua_pushstring(L, kinds[kind[i]]);
      lua_rawset(L, -4);
      lua_rawseti(L, -3, (lua_Integer)i + 1);
    } else {
      lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
  }
  /* the buffers out from under the results */
  for (int k = members ? 3 : 2; k > 0; k--) lua_remove(L, members ? -3 : -2);
}

/* file:list([group = "/"]) -> { names }, { name = "group" | "dataset" | "other" } */
static int f_list(lua_State *L) {
  const char *fn = "rodlab.h5file:list";
  rl_h5file *f = check_open(L, fn);
  push_names(L, fn, f, check_name(L, 2, fn, "/"), 1);
  return 2;
}

/* Integers stored as integers come back as Lua integers (step counts,
   node numbers), other values as floats. */
static void push_value(lua_State *L, double v, int integer) {
  lua_Integer i;
  if (integer && lua_numbertointeger(v, &i)) lua_pushinteger(L, i);
  else lua_pushnumber(L, v);
}

/* Nested tables of dims[level..rank-1] from buf, advancing *pos. */
static void push_nested(lua_State *L, const double *buf, const size_t *dims, int rank,
                        int level, size_t *pos, int integer) {
  if (level == rank) {
    push_value(L, buf[(*pos)++], integer);
    return;
  }
  luaL_checkstack(L, 2, "dataset too deeply nested");
  lua_createtable(L, hint(dims[level]), 0);
  for (size_t i = 0; i < dims[level]; i++) {
    push_nested(L, buf, dims, rank, level + 1, pos, integer);
    lua_rawseti(L, -2, (lua_Integer)i + 1);
  }
}

/* file:read(name) -> nested tables (a number for a scalar), { dims } */
/* f:read of a string dataset: { s, ... } and { n }. The strings are sized
   first, then copied into Lua userdata, so an error leaks nothing. */
static int read_strings(lua_State *L, const char *fn, rl_h5file *f, const char *name) {
  rl_err err;
  size_t n, total;
  if (rl_h5file_strings(f, name, NULL, 0, NULL, 0, &n, &total, &err) < 0)
    return luaL_error(L, "%s: %s", fn, err.msg);
  if (n > INT_MAX)
    return luaL_error(L, "%s: dataset '%s' in '%s' has %I strings: too many for a Lua table", fn,
                      name, rl_h5file_path(f), (lua_Integer)n);
  char *text = lua_newuserdatauv(L, total + 1, 0);
  size_t *ends = lua_newuserdatauv(L, (n + 1) * sizeof *ends, 0);
  const size_t cap_n = n, cap_text = total;
  if (rl_h5file_strings(f, name, text, cap_text, ends, cap_n, &n, &total, &err) < 0)
    return luaL_error(L, "%s: %s", fn, err.msg);
  lua_createtable(L, (int)n, 0);
  for (size_t i = 0, start = 0; i < n; start = ends[i], i++) {
    lua_pushlstring(L, text + start, ends[i] - start);
    lua_rawseti(L, -2, (lua_Integer)i + 1);
  }
  lua_createtable(L, 1, 0);
  lua_pushinteger(L, (lua_Integer)n);
  lua_rawseti(L, -2, 1);
  return 2;
}

static int f_read(lua_State *L) {
  const char *fn = "rodlab.h5file:read";
  rl_h5file *f = check_open(L, fn);
  const char *name = check_name(L, 2, fn, NULL);
  rl_err err;
  int rank;
  size_t dims[RL_H5_MAXRANK], count = 1;
  int strings = rl_h5file_is_string(f, name, &err);
  if (strings < 0) return luaL_error(L, "%s: %s", fn, err.msg);
  if (strings) return read_strings(L, fn, f, name);
  int integer = rl_h5file_is_integer(f, name, &err);
  if (integer < 0 || rl_h5file_dims(f, name, &rank, dims, &err) < 0)
    return luaL_error(L, "%s: %s", fn, err.msg);
  for (int i = 0; i < rank; i++) {
    if (dims[i] > INT_MAX) /* more than a Lua table holds in sequence */
      return luaL_error(L, "%s: dataset '%s' in '%s' has %I values along dimension %d: "
                        "too many for a Lua table", fn, name, rl_h5file_path(f),
                        (lua_Integer)dims[i], i + 1);
    count *= dims[i]; /* no overflow: rl_h5file_dims checked the product */
  }
  double *buf = lua_newuserdatauv(L, (count ? count : 1) * sizeof *buf, 0);
  if (rl_h5file_read(f, name, buf, count, &err) < 0)
    return luaL_error(L, "%s: %s", fn, err.msg);
  size_t pos = 0;
  push_nested(L, buf, dims, rank, 0, &pos, integer);
  lua_createtable(L, rank, 0);
  for (int i = 0; i < rank; i++) {
    lua_pushinteger(L, (lua_Integer)dims[i]);
    lua_rawseti(L, -2, i + 1);
  }
  return 2;
}

/* file:shape(name) -> { dims } of a numeric dataset, without reading it */
static int f_shape(lua_State *L) {
  const char *fn = "rodlab.h5file:shape";
  rl_h5file *f = check_open(L, fn);
  const char *name = check_name(L, 2, fn, NULL);
  rl_err err;
  int rank;
  size_t dims[RL_H5_MAXRANK];
  if (rl_h5file_dims(f, name, &rank, dims, &err) < 0) return luaL_error(L, "%s: %s", fn, err.msg);
  lua_createtable(L, rank, 0);
  for (int i = 0; i < rank; i++) {
    if (dims[i] > LUA_MAXINTEGER)
      return luaL_error(L, "%s: dataset '%s' in '%s' is too large", fn, name, rl_h5file_path(f));
    lua_pushinteger(L, (lua_Integer)dims[i]);
    lua_rawseti(L, -2, i + 1);
  }
  return 1;
}

/* One attribute's value: a number, an array of numbers or a string. */
static void push_attr(lua_State *L, const char *fn, rl_h5file *f, const char *obj,
                      const char *name) {
  rl_err err;
  int kind;
  size_t len;
  if (rl_h5file_attr_info(f, obj, name, &kind, &len, &err) < 0)
    luaL_error(L, "%s: %s", fn, err.msg);
  if (kind == RL_H5_STRING) {
    luaL_Buffer b;
    char *p = luaL_buffinitsize(L, &b, len + 1);
    if (rl_h5file_attr_string(f, obj, name, p, len + 1, &err) < 0)
      luaL_error(L, "%s: %s", fn, err.msg);
    luaL_pushresultsize(&b, len);
    return;
  }
  double *v = lua_newuserdatauv(L, (len ? len : 1) * sizeof *v, 0);
  if (rl_h5file_attr_numbers(f, obj, name, v, len, &err) < 0)
    luaL_error(L, "%s: %s", fn, err.msg);
  if (len == 1) {
    push_value(L, v[0], kind == RL_H5_INTEGER);
  } else {
    lua_createtable(L, hint(len), 0);
    for (size_t i = 0; i < len; i++) {
      push_value(L, v[i], kind == RL_H5_INTEGER);
      lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
  }
  lua_remove(L, -2); /* the buffer */
}

/* file:attrs([object = "/"]) -> { name = number | { numbers } | string } */
static int f_attrs(lua_State *L) {
  const char *fn = "rodlab.h5file:attrs";
  rl_h5file *f = check_open(L, fn);
  const char *obj = check_name(L, 2, fn, "/");
  push_names(L, fn, f, obj, 0);
  lua_Integer n = luaL_len(L, -1);
  lua_createtable(L, 0, (int)n);
  for (lua_Integer i = 1; i <= n; i++) {
    lua_rawgeti(L, -2, i);
    push_attr(L, fn, f, obj, lua_tostring(L, -1));
    lua_rawset(L, -3);
  }
  return 1;
}

/* file:records() -> the number of completed output records */
static int f_records(lua_State *L) {
  rl_h5file *f = check_open(L, "rodlab.h5file:records");
  long n = rl_h5file_records(f);
  lua_pushinteger(L, n < 0 ? 0 : n);
  return 1;
}

/* file:path() -> the path it was opened with */
static int f_path(lua_State *L) {
  lua_pushstring(L, rl_h5file_path(check_open(L, "rodlab.h5file:path")));
  return 1;
}

/* file:writer() -> the pid of the run writing the file (its lock,
   io/h5lock.h), true if one is and its pid is unknown, or false */
static int f_writer(lua_State *L) {
  long pid = 0;
  int held = h5_lock_writer(rl_h5file_path(check_open(L, "rodlab.h5file:writer")), &pid);
  if (held > 0 && pid > 0) lua_pushinteger(L, (lua_Integer)pid);
  else lua_pushboolean(L, held > 0);
  return 1;
}

/* file:close(); closing twice is harmless (__close and __gc call it too) */
static int f_close(lua_State *L) {
  lh5 *h = check_h5(L, 1);
  rl_h5file_close(h->f);
  h->f = NULL;
  return 0;
}

static int f_tostring(lua_State *L) {
  lh5 *h = check_h5(L, 1);
  if (!h->f) {
    lua_pushliteral(L, "rodlab.h5file: closed");
  } else {
    long n = rl_h5file_records(h->f);
    lua_pushfstring(L, "rodlab.h5file: %s (%I record%s)", rl_h5file_path(h->f),
                    (lua_Integer)(n < 0 ? 0 : n), n == 1 ? "" : "s");
  }
  return 1;
}

static const luaL_Reg h5_methods[] = {
  {"list", f_list},
  {"read", f_read},
  {"shape", f_shape},
  {"attrs", f_attrs},
  {"records", f_records},
  {"path", f_path},
  {"writer", f_writer},
  {"close", f_close},
  {NULL, NULL}
};

static const luaL_Reg h5_metamethods[] = {
  {"__index", NULL}, /* placeholder, set to the method table */
  {"__gc", f_close},
  {"__close", f_close},
  {"__tostring", f_tostring},
  {NULL, NULL}
};

void rl_lua_open_h5(lua_State *L) {
  luaL_newmetatable(L, RL_H5_MT);
  luaL_setfuncs(L, h5_metamethods, 0);
  luaL_newlibtable(L, h5_methods);
  luaL_setfuncs(L, h5_methods, 0);
  lua_setfield(L, -2, "__index");
  lua_pop(L, 1);
  lua_pushcfunction(L, l_open);
  lua_setfield(L, -2, "open");
}
