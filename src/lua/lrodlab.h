/*
** The Lua 5.4 binding of rodlab: one file per object (lrod.c, lsim.c,
** lwave.c, lh5.c), this header and lrodlab.c for the module and the shared
** option-table checks.
*/
#ifndef RL_LRODLAB_H
#define RL_LRODLAB_H

#include <lauxlib.h>
#include <lua.h>

#include "rod/rod.h"
#include "step/sim.h"

#define RL_ROD_MT "rodlab.rod"
#define RL_SIM_MT "rodlab.sim"
#define RL_WAVE_MT "rodlab.wave"
#define RL_H5_MT "rodlab.h5file"

/* Opens the standard libraries, makes `rodlab` a global and a loaded module,
   and puts the Lua part of rodlab (lua/) on package.path. */
void rl_lua_openlibs(lua_State *L);
int luaopen_rodlab(lua_State *L);

/*
** Command-line parameters name=value for rodlab.arg(). Values that read as
** numbers become numbers, "true"/"false" booleans, others strings. Returns
** 0, or -1 with a message on the stack for a malformed pair.
*/
int rl_lua_set_args(lua_State *L, int n, char **pairs);
/* After the script: 0, or -1 with a message on the stack naming each
   parameter given on the command line that the script never read. */
int rl_lua_check_args_used(lua_State *L);
/* Once per state, at the start of the first run: warn on stderr about
   command-line parameters not read so far, so a misspelling shows before a
   long run rather than only after it. */
void rl_lua_warn_unread_args(lua_State *L);
/* The scenario's path and source text, recorded in every output file. */
void rl_lua_set_scenario(lua_State *L, const char *path, const char *source);

/* Each object's file registers its metatable and adds its functions to the
   module table on top of the stack. */
void rl_lua_open_rod(lua_State *L);
void rl_lua_open_sim(lua_State *L);
void rl_lua_open_wave(lua_State *L);
void rl_lua_open_h5(lua_State *L);

/* A rod as Lua holds it: the C rod, the Lua Omega(s,t) if any, and the
   state that calls it (set by the sim before each evaluation). */
typedef struct rl_lrod {
  rl_rod *rod;
  lua_State *L;
  int omega_ref;  /* registry reference of the Omega function, or LUA_NOREF */
  int nsims;      /* sims holding this rod: close is deferred while > 0 */
  int closed;
} rl_lrod;

/* Registry field holding the message of the last failed Omega callback. */
#define RL_OMEGA_ERROR_KEY "rodlab.omegaerror"

/* Userdata access for the other binding files. */
rl_lrod *rl_lua_checklrod(lua_State *L, int idx);
rl_rod *rl_lua_checkrod(lua_State *L, int idx);
rl_sim *rl_lua_checksim(lua_State *L, int idx);
const rl_wave *rl_lua_checkwave(lua_State *L, int idx);
/* { total =, bend =, twist =, shear =, stretch =, tether = } */
void rl_lua_push_energy(lua_State *L, const rl_energy *e);

/*
** Option tables. rl_opt_check raises "<fn>: unknown key 'k' (= value)" for
** any key of the table at idx not in keys (NULL-terminated), suggesting the
** closest known key. The getters raise "<fn>: key 'k' must be a number, got
** string 'abc'" and similar; `required` makes a missing key an error.
** Errors carry the calling script's line (luaL_error level 1).
*/
void rl_opt_check(lua_State *L, int idx, const char *fn, const char *const keys[]);
int rl_opt_has(lua_State *L, int idx, const char *key);
double rl_opt_number(lua_State *L, int idx, const char *fn, const char *key,
                     double def, int required);
lua_Integer rl_opt_integer(lua_State *L, int idx, const char *fn, const char *key,
                           lua_Integer def, int required);
const char *rl_opt_string(lua_State *L, int idx, const char *fn, const char *key,
                          const char *def, int required);
int rl_opt_boolean(lua_State *L, int idx, const char *fn, const char *key, int def);
/* A sequence of exactly len numbers at key (or at idx itself if key is NULL). */
void rl_opt_vector(lua_State *L, int idx, const char *fn, const char *key,
                   double *out, int len);
/* A short printable form of the value at idx, for error messages. */
const char *rl_lua_describe(lua_State *L, int idx, char *buf, size_t len);

#endif
