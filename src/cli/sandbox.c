/*
** rodlab run --sandbox: a scenario file received from someone else runs
** without a shell (os.execute, io.popen), without native code
** (package.loadlib, C modules, binary chunks), without the debug library
** (which reaches the originals of the functions below), and reads and
** writes files only under the working directory: every Lua function that
** opens a file by name is wrapped to check the name first, and rodlab's own
** check theirs (rl_lua_check_path, the one path gate: rodlab.mkdir,
** write_table, with_scenario, check_path, sim:restore; rodlab.open and the
** output of sim:run are wrapped here).
*/
#define _XOPEN_SOURCE 700 /* realpath */
#include <limits.h>
#include <stdlib.h>
#include <string.h>

#include <lauxlib.h>
#include <lua.h>

#include "cli/cli.h"
#include "lua/lrodlab.h"

/*
** The wrapper of a function that opens files by name: upvalue 1 the
** original, 2 its name, 3 a bit mask of the arguments that are file names
** when they are strings, 4 whether a chunk must be text (its mode argument
** is then forced to "t").
*/
static int guarded(lua_State *L) {
  const char *fn = lua_tostring(L, lua_upvalueindex(2));
  lua_Integer mask = lua_tointeger(L, lua_upvalueindex(3));
  int mode_arg = (int)lua_tointeger(L, lua_upvalueindex(4));
  for (int arg = 1; arg <= 3; arg++)
    if ((mask >> (arg - 1) & 1) && lua_type(L, arg) == LUA_TSTRING) rl_lua_check_path(L, arg, fn);
  if (mode_arg) {
    if (lua_gettop(L) < mode_arg) lua_settop(L, mode_arg);
    lua_pushliteral(L, "t");
    lua_replace(L, mode_arg);
  }
  int n = lua_gettop(L);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, n, LUA_MULTRET);
  return lua_gettop(L);
}

/* t[name] = guarded(t[name]) */
static void guard(lua_State *L, int t, const char *name, const char *fn, int mask, int mode_arg) {
  if (lua_getfield(L, t, name) != LUA_TFUNCTION) {
    lua_pop(L, 1);
    return;
  }
  lua_pushstring(L, fn);
  lua_pushinteger(L, mask);
  lua_pushinteger(L, mode_arg);
  lua_pushcclosure(L, guarded, 4);
  lua_setfield(L, t, name);
}

/* Removes t[name]; a call of it says why it is missing. */
static int refused(lua_State *L) {
  return luaL_error(L, "%s is not available under rodlab run --sandbox",
                    lua_tostring(L, lua_upvalueindex(1)));
}

static void refuse(lua_State *L, int t, const char *name, const char *fn) {
  lua_pushstring(L, fn);
  lua_pushcclosure(L, refused, 1);
  lua_setfield(L, t, name);
}

/* sim:run with its output file (and the .xdmf beside it) checked. */
static int guarded_run(lua_State *L) {
  if (lua_type(L, 2) == LUA_TTABLE) {
    lua_pushliteral(L, "output");
    if (lua_rawget(L, 2) == LUA_TSTRING) {
      rl_lua_check_path(L, lua_gettop(L), "sim:run");
      size_t len;
      const char *out = lua_tolstring(L, -1, &len);
      if (len >= 3 && strcmp(out + len - 3, ".h5") == 0) len -= 3;
      lua_pushlstring(L, out, len);
      lua_pushliteral(L, ".xdmf");
      lua_concat(L, 2);
      rl_lua_check_path(L, lua_gettop(L), "sim:run");
      lua_pop(L, 1);
    }
    lua_pop(L, 1);
  }
  int n = lua_gettop(L);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, n, LUA_MULTRET);
  return lua_gettop(L);
}

/* dofile([path]): as Lua's, for text chunks only. */
static int sandbox_dofile(lua_State *L) {
  const char *path = luaL_optstring(L, 1, NULL);
  if (path) rl_lua_check_path(L, 1, "dofile");
  lua_settop(L, 1);
  if (luaL_loadfilex(L, path, "t") != LUA_OK) return lua_error(L);
  lua_call(L, 0, LUA_MULTRET);
  return lua_gettop(L) - 1;
}

/* The searcher of Lua modules on rodlab's own library only (upvalue 1: its
   path), whatever package.path says; text chunks only. */
static int search_library(lua_State *L) {
  const char *name = luaL_checkstring(L, 1);
  lua_getglobal(L, "package");
  lua_getfield(L, -1, "searchpath");
  lua_pushstring(L, name);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_call(L, 2, 2);
  if (lua_isnil(L, -2)) {
    lua_pushfstring(L, "\n\tno module '%s' in rodlab's library (rodlab run --sandbox)", name);
    return 1;
  }
  const char *file = lua_tostring(L, -2);
  if (luaL_loadfilex(L, file, "t") != LUA_OK)
    return luaL_error(L, "error loading module '%s' from file '%s':\n\t%s", name, file,
                      lua_tostring(L, -1));
  lua_pushstring(L, file);
  return 2;
}

void rl_cli_sandbox(lua_State *L, const char *luadir) {
  char cwd[PATH_MAX];
  if (!realpath(".", cwd)) luaL_error(L, "--sandbox: cannot resolve the working directory");
  rl_lua_set_sandbox(L, cwd); /* rodlab's own functions check their names from now on */

  lua_getglobal(L, "os");
  int t = lua_gettop(L);
  refuse(L, t, "execute", "os.execute");
  refuse(L, t, "tmpname", "os.tmpname"); /* a file outside the working directory */
  guard(L, t, "remove", "os.remove", 1, 0);
  guard(L, t, "rename", "os.rename", 3, 0);
  lua_pop(L, 1);

  lua_getglobal(L, "io");
  t = lua_gettop(L);
  refuse(L, t, "popen", "io.popen");
  guard(L, t, "open", "io.open", 1, 0);
  guard(L, t, "lines", "io.lines", 1, 0);
  guard(L, t, "input", "io.input", 1, 0);
  guard(L, t, "output", "io.output", 1, 0);
  lua_pop(L, 1);

  lua_pushglobaltable(L);
  t = lua_gettop(L);
  lua_pushcfunction(L, sandbox_dofile);
  lua_setfield(L, t, "dofile");
  guard(L, t, "loadfile", "loadfile", 1, 2);
  guard(L, t, "load", "load", 0, 3);
  lua_pop(L, 1);

  lua_getglobal(L, "rodlab");
  t = lua_gettop(L);
  guard(L, t, "open", "rodlab.open", 1, 0);
  lua_pop(L, 1);
  luaL_getmetatable(L, RL_SIM_MT); /* the methods: __index's upvalue */
  lua_getfield(L, -1, "__index");
  lua_getupvalue(L, -1, 1);
  lua_getfield(L, -1, "run");
  lua_pushcclosure(L, guarded_run, 1);
  lua_setfield(L, -2, "run");
  lua_pop(L, 3);

  /* no debug library but its traceback */
  lua_createtable(L, 0, 1);
  lua_getglobal(L, "debug");
  lua_getfield(L, -1, "traceback");
  lua_setfield(L, -3, "traceback");
  lua_pop(L, 1);
  lua_pushvalue(L, -1);
  lua_setglobal(L, "debug");
  lua_getglobal(L, "package");
  t = lua_gettop(L);
  lua_getfield(L, t, "loaded");
  lua_pushvalue(L, t - 1);
  lua_setfield(L, -2, "debug");
  lua_pop(L, 1);

  /* modules: Lua files of rodlab's library only */
  refuse(L, t, "loadlib", "package.loadlib");
  lua_pushliteral(L, "");
  lua_setfield(L, t, "cpath");
  lua_pushfstring(L, "%s/?.lua;%s/?/init.lua", luadir, luadir);
  lua_pushvalue(L, -1);
  lua_setfield(L, t, "path");
  lua_createtable(L, 2, 0);
  lua_getfield(L, t, "searchers");
  lua_rawgeti(L, -1, 1); /* package.preload */
  lua_rawseti(L, -3, 1);
  lua_pop(L, 1);
  lua_insert(L, -2);
  lua_pushcclosure(L, search_library, 1);
  lua_rawseti(L, -2, 2);
  lua_setfield(L, t, "searchers");
  lua_pop(L, 2); /* package, the debug table */
}
