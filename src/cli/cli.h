/*
** The rodlab command line (main.c) and its interactive REPL (repl.c),
** modelled on lua.c of Lua 5.4.
*/
#ifndef RL_CLI_H
#define RL_CLI_H

#include <lua.h>

#define RL_PROGNAME "rodlab"

/* Prints "pname: msg" (or just msg if pname is NULL) on stderr. */
void rl_cli_message(const char *pname, const char *msg);

/* If status is not LUA_OK, prints the message on top of the stack and pops
   it. Returns status. */
int rl_cli_report(lua_State *L, const char *pname, int status);

/*
** lua_pcall with a traceback message handler and, while the call runs, a
** handler of SIGINT, SIGTERM and SIGHUP: the first one stops Lua code by a
** hook ("interrupted!") and a C loop in sim:step by the flag the sims are
** handed; a second one of the same kind terminates.
*/
int rl_cli_docall(lua_State *L, int narg, int nres);

/*
** Reads, evaluates and prints until end of input. With a terminal on stdin
** it uses readline (history in ~/.rodlab_history); otherwise it reads plain
** lines without prompts. Returns the number of commands that failed.
*/
int rl_cli_repl(lua_State *L);

/* rodlab run --sandbox: restricts the state before the script runs
   (sandbox.c); luadir is rodlab's Lua library, the only place modules are
   then loaded from. */
void rl_cli_sandbox(lua_State *L, const char *luadir);

#endif
