/*
** The rodlab module table, command-line parameters, scenario metadata and
** the option-table checks shared by every binding file.
*/
#include "lua/lrodlab.h"

#include <errno.h>
#include <lualib.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "version.h"

#define ARGS_KEY "rodlab.args"        /* registry: name -> value */
#define ARGS_USED_KEY "rodlab.argsused" /* registry: name -> true */
#define ARGS_WARNED_KEY "rodlab.argswarned" /* registry: true once warned */
#define SCENARIO_KEY "rodlab.scenario" /* registry: { path =, source = } */
#define COMMAND_LINE_KEY "rodlab.commandline" /* registry: the host's argv, joined */
#define INTERRUPT_KEY "rodlab.interrupt" /* registry: light userdata, the flag */

/* ---------- value descriptions and option tables ---------- */

const char *rl_lua_describe(lua_State *L, int idx, char *buf, size_t len) {
  switch (lua_type(L, idx)) {
  case LUA_TNUMBER:
    if (lua_isinteger(L, idx))
      snprintf(buf, len, "%lld", (long long)lua_tointeger(L, idx));
    else
      snprintf(buf, len, "%.14g", lua_tonumber(L, idx));
    break;
  case LUA_TSTRING: snprintf(buf, len, "string '%.40s'", lua_tostring(L, idx)); break;
  case LUA_TBOOLEAN: snprintf(buf, len, "%s", lua_toboolean(L, idx) ? "true" : "false"); break;
  case LUA_TNIL: snprintf(buf, len, "nil"); break;
  default:
    if (luaL_getmetafield(L, idx, "__name") == LUA_TSTRING) { /* as luaL_typeerror */
      snprintf(buf, len, "a %s", lua_tostring(L, -1));
      lua_pop(L, 1);
    } else {
      snprintf(buf, len, "a %s", luaL_typename(L, idx));
    }
    break;
  }
  return buf;
}

int rl_lua_error(lua_State *L, const char *fn, const rl_err *e) {
  return luaL_error(L, "%s: %s", fn, e->msg);
}

/* Edit distance, for "did you mean" hints; short keys only. */
static size_t edit_distance(const char *a, const char *b) {
  size_t la = strlen(a), lb = strlen(b), row[64];
  if (la >= 63 || lb >= 63) return (size_t)-1;
  for (size_t j = 0; j <= lb; j++) row[j] = j;
  for (size_t i = 1; i <= la; i++) {
    size_t prev = row[0];
    row[0] = i;
    for (size_t j = 1; j <= lb; j++) {
      size_t cur = row[j];
      size_t best = prev + (a[i - 1] != b[j - 1]);
      if (row[j] + 1 < best) best = row[j] + 1;
      if (row[j - 1] + 1 < best) best = row[j - 1] + 1;
      row[j] = best;
      prev = cur;
    }
  }
  return row[lb];
}

void rl_opt_check(lua_State *L, int idx, const char *fn, const char *const keys[]) {
  idx = lua_absindex(L, idx);
  luaL_checktype(L, idx, LUA_TTABLE);
  lua_pushnil(L);
  while (lua_next(L, idx)) {
    char val[80];
    if (lua_type(L, -2) != LUA_TSTRING) {
      char key[80];
      luaL_error(L, "%s: unexpected positional entry [%s] = %s in the option table", fn,
                 rl_lua_describe(L, -2, key, sizeof key),
                 rl_lua_describe(L, -1, val, sizeof val));
    }
    const char *k = lua_tostring(L, -2);
    int known = 0;
    const char *closest = NULL;
    size_t best = 3; /* suggest only near misses */
    for (const char *const *p = keys; *p; p++) {
      if (strcmp(k, *p) == 0) {
        known = 1;
        break;
      }
      size_t d = edit_distance(k, *p);
      if (d < best) {
        best = d;
        closest = *p;
      }
    }
    if (!known) {
      luaL_Buffer b;
      luaL_buffinit(L, &b);
      for (const char *const *p = keys; *p; p++) {
        if (p != keys) luaL_addstring(&b, ", ");
        luaL_addstring(&b, *p);
      }
      luaL_pushresult(&b);
      if (closest)
        luaL_error(L, "%s: unknown key '%s' (= %s); did you mean '%s'? Known keys: %s", fn, k,
                   rl_lua_describe(L, -2, val, sizeof val), closest, lua_tostring(L, -1));
      luaL_error(L, "%s: unknown key '%s' (= %s); known keys: %s", fn, k,
                 rl_lua_describe(L, -2, val, sizeof val), lua_tostring(L, -1));
    }
    lua_pop(L, 1);
  }
}

/* Push t[key] without metamethods: an option table is plain data, and a
   metamethod could close the object being configured. */
static int raw_field(lua_State *L, int idx, const char *key) {
  idx = lua_absindex(L, idx);
  lua_pushstring(L, key);
  return lua_rawget(L, idx);
}

int rl_opt_has(lua_State *L, int idx, const char *key) {
  int t = raw_field(L, idx, key);
  lua_pop(L, 1);
  return t != LUA_TNIL;
}

/* Push t[key]; error if required and missing. Returns 0 if nil. */
static int opt_get(lua_State *L, int idx, const char *fn, const char *key, int required) {
  if (raw_field(L, idx, key) == LUA_TNIL) {
    lua_pop(L, 1);
    if (required) luaL_error(L, "%s: missing key '%s'", fn, key);
    return 0;
  }
  return 1;
}

double rl_opt_number(lua_State *L, int idx, const char *fn, const char *key,
                     double def, int required) {
  if (!opt_get(L, idx, fn, key, required)) return def;
  if (lua_type(L, -1) != LUA_TNUMBER) {
    char val[80];
    luaL_error(L, "%s: key '%s' must be a number, got %s", fn, key,
               rl_lua_describe(L, -1, val, sizeof val));
  }
  double v = lua_tonumber(L, -1);
  lua_pop(L, 1);
  return v;
}

lua_Integer rl_opt_integer(lua_State *L, int idx, const char *fn, const char *key,
                           lua_Integer def, int required) {
  if (!opt_get(L, idx, fn, key, required)) return def;
  int ok;
  lua_Integer v = lua_tointegerx(L, -1, &ok);
  if (!ok || lua_type(L, -1) != LUA_TNUMBER) {
    char val[80];
    luaL_error(L, "%s: key '%s' must be an integer, got %s", fn, key,
               rl_lua_describe(L, -1, val, sizeof val));
  }
  lua_pop(L, 1);
  return v;
}

lua_Integer rl_opt_range(lua_State *L, int idx, const char *fn, const char *key,
                         lua_Integer def, int required, lua_Integer lo, lua_Integer hi) {
  lua_Integer v = rl_opt_integer(L, idx, fn, key, def, required);
  if (v < lo || v > hi) luaL_error(L, "%s: '%s' must be in %I..%I, got %I", fn, key, lo, hi, v);
  return v;
}

lua_Integer rl_lua_checkrange(lua_State *L, int arg, const char *fn, const char *what,
                              lua_Integer def, lua_Integer lo, lua_Integer hi) {
  lua_Integer v = luaL_optinteger(L, arg, def);
  if (v < lo || v > hi) luaL_error(L, "%s: %s must be in %I..%I, got %I", fn, what, lo, hi, v);
  return v;
}

const char *rl_opt_string(lua_State *L, int idx, const char *fn, const char *key,
                          const char *def, int required) {
  if (!opt_get(L, idx, fn, key, required)) return def;
  if (lua_type(L, -1) != LUA_TSTRING) {
    char val[80];
    luaL_error(L, "%s: key '%s' must be a string, got %s", fn, key,
               rl_lua_describe(L, -1, val, sizeof val));
  }
  size_t len;
  const char *s = lua_tolstring(L, -1, &len);
  if (strlen(s) != len) luaL_error(L, "%s: key '%s' holds a NUL byte", fn, key);
  lua_pop(L, 1); /* still referenced by the option table */
  return s;
}

int rl_opt_boolean(lua_State *L, int idx, const char *fn, const char *key, int def) {
  if (!opt_get(L, idx, fn, key, 0)) return def;
  if (!lua_isboolean(L, -1)) {
    char val[80];
    luaL_error(L, "%s: key '%s' must be true or false, got %s", fn, key,
               rl_lua_describe(L, -1, val, sizeof val));
  }
  int v = lua_toboolean(L, -1);
  lua_pop(L, 1);
  return v;
}

void rl_opt_vector(lua_State *L, int idx, const char *fn, const char *key,
                   double *out, int len) {
  char val[80];
  if (key) {
    opt_get(L, idx, fn, key, 1);
  } else {
    lua_pushvalue(L, idx);
    key = "argument";
  }
  if (!lua_istable(L, -1))
    luaL_error(L, "%s: '%s' must be a table of %d numbers, got %s", fn, key, len,
               rl_lua_describe(L, -1, val, sizeof val));
  size_t n = lua_rawlen(L, -1);
  if (n != (size_t)len)
    luaL_error(L, "%s: '%s' must hold %d numbers, got %I", fn, key, len, (lua_Integer)n);
  for (int i = 0; i < len; i++) {
    if (lua_rawgeti(L, -1, i + 1) != LUA_TNUMBER)
      luaL_error(L, "%s: '%s'[%d] must be a number, got %s", fn, key, i + 1,
                 rl_lua_describe(L, -1, val, sizeof val));
    out[i] = lua_tonumber(L, -1);
    lua_pop(L, 1);
  }
  lua_pop(L, 1);
}

/* ---------- command-line parameters ---------- */

int rl_lua_set_args(lua_State *L, int n, char **pairs) {
  lua_newtable(L);
  for (int i = 0; i < n; i++) {
    const char *eq = strchr(pairs[i], '=');
    if (!eq || eq == pairs[i]) {
      lua_pop(L, 1);
      lua_pushfstring(L, "malformed parameter '%s': expected name=value", pairs[i]);
      return -1;
    }
    lua_pushlstring(L, pairs[i], (size_t)(eq - pairs[i]));
    const char *v = eq + 1;
    if (strcmp(v, "true") == 0)
      lua_pushboolean(L, 1);
    else if (strcmp(v, "false") == 0)
      lua_pushboolean(L, 0);
    else if (lua_stringtonumber(L, v) == 0)
      lua_pushstring(L, v);
    lua_settable(L, -3);
  }
  lua_setfield(L, LUA_REGISTRYINDEX, ARGS_KEY);
  lua_newtable(L);
  lua_setfield(L, LUA_REGISTRYINDEX, ARGS_USED_KEY);
  return 0;
}

/* The message of rl_lua_check_args_used, for parameters given `where`. */
static int args_unread(lua_State *L, const char *where) {
  if (lua_getfield(L, LUA_REGISTRYINDEX, ARGS_KEY) != LUA_TTABLE) {
    lua_pop(L, 1);
    return 0;
  }
  int args = lua_gettop(L);
  lua_getfield(L, LUA_REGISTRYINDEX, ARGS_USED_KEY);
  lua_pushliteral(L, ""); /* the unused names so far */
  int used = args + 1, names = args + 2, unused = 0;
  lua_pushnil(L);
  while (lua_next(L, args)) {
    lua_pop(L, 1);
    lua_pushvalue(L, -1);
    int seen = lua_gettable(L, used) != LUA_TNIL;
    lua_pop(L, 1);
    if (!seen) {
      lua_pushvalue(L, names);
      lua_pushstring(L, unused++ ? ", " : "");
      lua_pushvalue(L, -3);
      lua_concat(L, 3);
      lua_replace(L, names);
    }
  }
  if (!unused) {
    lua_settop(L, args - 1);
    return 0;
  }
  lua_pushfstring(L, "the script never read the parameter%s %s given %s "
                  "(misspelled? the script reads its parameters with rodlab.arg)",
                  unused > 1 ? "s" : "", lua_tostring(L, names), where);
  lua_replace(L, args);
  lua_settop(L, args);
  return -1;
}

int rl_lua_check_args_used(lua_State *L) { return args_unread(L, "on the command line"); }

void rl_lua_warn_unread_args(lua_State *L) {
  int warned = lua_getfield(L, LUA_REGISTRYINDEX, ARGS_WARNED_KEY) != LUA_TNIL;
  lua_pop(L, 1);
  if (warned) return;
  lua_pushboolean(L, 1);
  lua_setfield(L, LUA_REGISTRYINDEX, ARGS_WARNED_KEY);
  if (rl_lua_check_args_used(L)) {
    fprintf(stderr, "rodlab: warning: so far %s\n", lua_tostring(L, -1));
    lua_pop(L, 1);
  }
}

/* rodlab.arg(name [, default]): the command-line value of name=value. */
static int l_arg(lua_State *L) {
  const char *name = luaL_checkstring(L, 1);
  int hasdef = !lua_isnoneornil(L, 2);
  if (lua_getfield(L, LUA_REGISTRYINDEX, ARGS_KEY) != LUA_TTABLE ||
      lua_getfield(L, -1, name) == LUA_TNIL) {
    if (!hasdef)
      return luaL_error(L, "rodlab.arg: parameter '%s' is required: give %s=VALUE on the "
                        "command line", name, name);
    lua_pushvalue(L, 2);
    return 1;
  }
  if (hasdef && lua_type(L, -1) != lua_type(L, 2)) {
    char val[80];
    return luaL_error(L, "rodlab.arg: parameter '%s' must be a %s like its default, got %s",
                      name, luaL_typename(L, 2), rl_lua_describe(L, -1, val, sizeof val));
  }
  lua_getfield(L, LUA_REGISTRYINDEX, ARGS_USED_KEY);
  lua_pushboolean(L, 1);
  lua_setfield(L, -2, name);
  lua_pop(L, 1);
  return 1;
}

/* rodlab.args(): a copy of every name=value given, read or not. */
static int l_args(lua_State *L) {
  lua_newtable(L);
  if (lua_getfield(L, LUA_REGISTRYINDEX, ARGS_KEY) == LUA_TTABLE) {
    lua_pushnil(L);
    while (lua_next(L, -2)) {
      lua_pushvalue(L, -2);
      lua_insert(L, -2);
      lua_settable(L, -5);
    }
  }
  lua_pop(L, 1);
  return 1;
}

/*
** rodlab.with_params(params, fn, ...) -> the results of fn(...), run with
** params (name -> number, string or boolean) in place of the command-line
** parameters: rodlab.arg reads them with the same checks, and one that fn
** never read is an error afterwards. The previous parameters come back
** however fn ends.
*/
static int l_with_params(lua_State *L) {
  static const char *const keys[] = {ARGS_KEY, ARGS_USED_KEY, ARGS_WARNED_KEY};
  int nargs = lua_gettop(L) - 2;
  luaL_checktype(L, 1, LUA_TTABLE);
  luaL_checktype(L, 2, LUA_TFUNCTION);
  lua_newtable(L); /* the copy fn sees */
  lua_pushnil(L);
  while (lua_next(L, 1)) {
    int t = lua_type(L, -1);
    if (lua_type(L, -2) != LUA_TSTRING ||
        (t != LUA_TNUMBER && t != LUA_TSTRING && t != LUA_TBOOLEAN)) {
      char k[80], v[80];
      return luaL_error(L, "rodlab.with_params: parameters must be name = number, string or "
                        "boolean, got [%s] = %s", rl_lua_describe(L, -2, k, sizeof k),
                        rl_lua_describe(L, -1, v, sizeof v));
    }
    lua_pushvalue(L, -2);
    lua_insert(L, -2);
    lua_settable(L, -4);
  }
  int copy = lua_gettop(L);
  for (int i = 0; i < 3; i++) lua_getfield(L, LUA_REGISTRYINDEX, keys[i]); /* saved */
  lua_pushvalue(L, copy);
  lua_setfield(L, LUA_REGISTRYINDEX, ARGS_KEY);
  lua_newtable(L);
  lua_setfield(L, LUA_REGISTRYINDEX, ARGS_USED_KEY);
  lua_pushnil(L);
  lua_setfield(L, LUA_REGISTRYINDEX, ARGS_WARNED_KEY);
  int base = lua_gettop(L);
  lua_pushvalue(L, 2);
  for (int i = 0; i < nargs; i++) lua_pushvalue(L, 3 + i);
  int status = lua_pcall(L, nargs, LUA_MULTRET, 0);
  if (status == LUA_OK && args_unread(L, "to rodlab.with_params") != 0) status = LUA_ERRRUN;
  for (int i = 2; i >= 0; i--) { /* restore */
    lua_pushvalue(L, base - 2 + i);
    lua_setfield(L, LUA_REGISTRYINDEX, keys[i]);
  }
  if (status != LUA_OK) return lua_error(L);
  return lua_gettop(L) - base;
}

/* rodlab.mkdir(path) -> true | nil, message, errno: makes path and its
   missing parents (mkdir -p, without a shell). */
static int l_mkdir(lua_State *L) {
  size_t len;
  const char *path = luaL_checklstring(L, 1, &len);
  if (len == 0 || strlen(path) != len) {
    lua_pushnil(L);
    lua_pushfstring(L, "rodlab.mkdir: invalid path '%s'", path);
    lua_pushinteger(L, EINVAL);
    return 3;
  }
  luaL_Buffer b;
  char *p = luaL_buffinitsize(L, &b, len + 1);
  memcpy(p, path, len + 1);
  for (size_t i = 1; i <= len; i++) {
    if (p[i] != '/' && p[i] != '\0') continue;
    char c = p[i];
    p[i] = '\0';
    struct stat st;
    if (mkdir(p, 0777) != 0 && !(errno == EEXIST && stat(p, &st) == 0 && S_ISDIR(st.st_mode))) {
      int en = errno == EEXIST ? ENOTDIR : errno;
      lua_pushnil(L);
      lua_pushfstring(L, "%s: %s", p, strerror(en));
      lua_pushinteger(L, en);
      return 3;
    }
    p[i] = c;
  }
  lua_pushboolean(L, 1);
  return 1;
}

void rl_lua_set_scenario(lua_State *L, const char *path, const char *source) {
  lua_createtable(L, 0, 2);
  lua_pushstring(L, path);
  lua_setfield(L, -2, "path");
  lua_pushstring(L, source);
  lua_setfield(L, -2, "source");
  lua_setfield(L, LUA_REGISTRYINDEX, SCENARIO_KEY);
}

void rl_lua_set_command_line(lua_State *L, int argc, char **argv) {
  luaL_Buffer b;
  luaL_buffinit(L, &b);
  for (int i = 0; i < argc; i++) {
    if (i) luaL_addchar(&b, ' ');
    luaL_addstring(&b, argv[i]);
  }
  luaL_pushresult(&b);
  lua_setfield(L, LUA_REGISTRYINDEX, COMMAND_LINE_KEY);
}

void rl_lua_run_meta(lua_State *L, rl_h5_meta *meta) {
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
  lua_getfield(L, LUA_REGISTRYINDEX, COMMAND_LINE_KEY);
  meta->command_line = lua_tostring(L, -1);
  lua_rawseti(L, keep, 3);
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

void rl_lua_set_interrupt(lua_State *L, volatile sig_atomic_t *flag) {
  lua_pushlightuserdata(L, (void *)flag);
  lua_setfield(L, LUA_REGISTRYINDEX, INTERRUPT_KEY);
}

volatile sig_atomic_t *rl_lua_interrupt(lua_State *L) {
  lua_getfield(L, LUA_REGISTRYINDEX, INTERRUPT_KEY);
  volatile sig_atomic_t *flag = lua_touserdata(L, -1);
  lua_pop(L, 1);
  return flag;
}

/* ---------- the module ---------- */

/* rodlab.clock() -> wall-clock seconds (monotonic), for timing runs; os.clock
   is CPU time summed over threads. */
static int l_clock(lua_State *L) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  lua_pushnumber(L, (lua_Number)ts.tv_sec + 1e-9 * (lua_Number)ts.tv_nsec);
  return 1;
}

static const luaL_Reg rodlab_funcs[] = {
  {"arg", l_arg},
  {"args", l_args},
  {"clock", l_clock},
  {"with_params", l_with_params},
  {"mkdir", l_mkdir},
  {NULL, NULL}
};

int luaopen_rodlab(lua_State *L) {
  luaL_newlib(L, rodlab_funcs);
  lua_pushstring(L, RL_VERSION);
  lua_setfield(L, -2, "version");
  lua_pushstring(L, RL_GIT_REV);
  lua_setfield(L, -2, "git_revision");
  rl_lua_open_rod(L);
  rl_lua_open_wave(L);
  rl_lua_open_sim(L);
  rl_lua_open_h5(L);
  rl_lua_open_mpi(L);
  rl_lua_open_table(L);
  return 1;
}

/* package[field] without its entries in the working directory ("./..."):
   a script or a require must not pick up code from wherever it is run. */
static void drop_cwd_entries(lua_State *L, const char *field) {
  lua_getfield(L, -1, field);
  const char *p = lua_tostring(L, -1);
  luaL_Buffer b;
  luaL_buffinit(L, &b);
  int first = 1;
  while (p && *p) {
    const char *end = strchr(p, ';');
    size_t len = end ? (size_t)(end - p) : strlen(p);
    if (len > 0 && strncmp(p, "./", 2) != 0) {
      if (!first) luaL_addchar(&b, ';');
      luaL_addlstring(&b, p, len);
      first = 0;
    }
    p += len + (end != NULL);
  }
  luaL_pushresult(&b);
  lua_setfield(L, -3, field);
  lua_pop(L, 1);
}

void rl_lua_openlibs(lua_State *L, const char *luadir) {
  luaL_openlibs(L);
  lua_getglobal(L, "package");
  if (!getenv("LUA_PATH_5_4") && !getenv("LUA_PATH")) drop_cwd_entries(L, "path");
  if (!getenv("LUA_CPATH_5_4") && !getenv("LUA_CPATH")) drop_cwd_entries(L, "cpath");
  lua_pushfstring(L, "%s/?.lua;%s/?/init.lua;", luadir, luadir);
  lua_getfield(L, -2, "path");
  lua_concat(L, 2);
  lua_setfield(L, -2, "path");
  lua_pop(L, 1);
  luaL_requiref(L, "rodlab", luaopen_rodlab, 1);
  lua_pop(L, 1);
}
