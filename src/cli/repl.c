/*
** The read-eval-print loop of rodlab, after lua.c of Lua 5.4: an expression
** prints its value, an incomplete statement continues on the next line, an
** error prints a traceback and the session goes on. On a terminal, GNU
** readline edits the line and keeps a history in ~/.rodlab_history; Ctrl-C
** abandons the line being edited, or interrupts the running command.
** Results are printed, and Tab completes, by the Lua module rodlab.repl,
** which also gives the global 'help'.
*/
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/select.h>
#include <unistd.h>

#include <readline/history.h>
#include <readline/readline.h>

#include <lauxlib.h>
#include <lua.h>

#include "cli/cli.h"
#include "version.h"

#define PROMPT RL_PROGNAME "> "
#define PROMPT2 RL_PROGNAME ">> "
#define HISTORY_NAME ".rodlab_history"
#define HISTORY_MAX 1000

/* mark in error messages for incomplete statements */
#define EOFMARK "<eof>"
#define marklen (sizeof(EOFMARK) / sizeof(char) - 1)

/* Outcomes of reading a line. */
enum { LINE_OK, LINE_EOF, LINE_CANCEL };

/* Outcomes of loadline besides the status codes of Lua. */
#define STATUS_EOF (-1)
#define STATUS_CANCEL (-2)

static int use_readline = 0;       /* stdin is a terminal */
static char *history_path = NULL; /* NULL: no history file */

/*
** {==================================================================
** Reading lines
** ===================================================================
*/

static volatile sig_atomic_t prompt_sigint = 0;
static char *tty_line = NULL;
static int tty_done = 0;

static void on_prompt_sigint(int sig) {
  (void)sig;
  prompt_sigint = 1;
}

static void on_line(char *line) {
  rl_callback_handler_remove(); /* no new prompt before the line has run */
  tty_line = line;
  tty_done = 1;
}

/*
** readline's alternate interface, so that Ctrl-C can abandon the line: the
** signal is blocked except inside pselect, which it interrupts. Sets *line
** to a malloc'ed line for LINE_OK.
*/
static int read_tty(const char *prompt, char **line) {
  struct sigaction sa, oldsa;
  sigset_t block, oldmask;
  int result;
  sa.sa_handler = on_prompt_sigint;
  sa.sa_flags = 0;
  sigemptyset(&sa.sa_mask);
  sigemptyset(&block);
  sigaddset(&block, SIGINT);
  sigprocmask(SIG_BLOCK, &block, &oldmask);
  sigaction(SIGINT, &sa, &oldsa);
  prompt_sigint = 0;
  tty_done = 0;
  tty_line = NULL;
  rl_callback_handler_install(prompt, on_line);
  for (;;) {
    int fd = fileno(rl_instream);
    fd_set in;
    if (tty_done || prompt_sigint)
      break;
    FD_ZERO(&in);
    FD_SET(fd, &in);
    if (pselect(fd + 1, &in, NULL, NULL, NULL, &oldmask) > 0)
      rl_callback_read_char();
    else if (errno != EINTR)
      break; /* the terminal is gone: end of input */
  }
  if (tty_done) {
    result = tty_line ? LINE_OK : LINE_EOF;
  } else {
    if (prompt_sigint)
      rl_echo_signal_char(SIGINT);
    rl_free_line_state();
    rl_callback_sigcleanup();
    rl_callback_handler_remove();
    fputc('\n', rl_outstream);
    result = prompt_sigint ? LINE_CANCEL : LINE_EOF;
  }
  sigaction(SIGINT, &oldsa, NULL);
  sigprocmask(SIG_SETMASK, &oldmask, NULL);
  *line = tty_line;
  return result;
}

/* Without a terminal: a plain line and no prompt, for pipes and tests. */
static int read_plain(char **line) {
  size_t size = 0;
  *line = NULL;
  if (getline(line, &size, stdin) < 0) {
    free(*line);
    return LINE_EOF;
  }
  return LINE_OK;
}

/* Keeps a complete statement in the history, on disk too. */
static void saveline(const char *line) {
  if (!use_readline || line[0] == '\0')
    return;
  add_history(line);
  if (history_path)
    append_history(1, history_path);
}

/*
** Tab completion and the printing of results are rodlab.repl's (a Lua
** module): the fields and methods of tables and rodlab objects, the
** documented fields (sim.t, rod.length) included.
*/
static lua_State *completionL = NULL;
static const char repl_key = 'r';       /* registry: the rodlab.repl module, if loaded */
static const char completion_key = 'c'; /* registry: the current matches */

/* Pushes rodlab.repl's field name, or nil. */
static int repl_field(lua_State *L, const char *name) {
  if (lua_rawgetp(L, LUA_REGISTRYINDEX, &repl_key) != LUA_TTABLE) return lua_type(L, -1);
  lua_getfield(L, -1, name);
  lua_remove(L, -2);
  return lua_type(L, -1);
}

/* completion_collect(text): the matches of text in a table, in the registry. */
static int completion_collect(lua_State *L) {
  if (repl_field(L, "complete") != LUA_TFUNCTION) return 0;
  lua_pushvalue(L, 1);
  lua_call(L, 1, 1);
  lua_rawsetp(L, LUA_REGISTRYINDEX, &completion_key);
  return 0;
}

static char *completion_next(const char *text, int state) {
  lua_State *L = completionL;
  char *match = NULL;
  int top = lua_gettop(L);
  if (state == 0) {
    lua_pushnil(L);
    lua_rawsetp(L, LUA_REGISTRYINDEX, &completion_key);
    lua_pushcfunction(L, completion_collect);
    lua_pushstring(L, text);
    if (lua_pcall(L, 1, 0, 0) != LUA_OK)
      lua_pop(L, 1); /* no matches then */
  }
  if (lua_rawgetp(L, LUA_REGISTRYINDEX, &completion_key) == LUA_TTABLE &&
      lua_rawgeti(L, -1, state + 1) == LUA_TSTRING)
    match = strdup(lua_tostring(L, -1));
  lua_settop(L, top);
  return match;
}

static char **complete(const char *text, int start, int end) {
  (void)start;
  (void)end;
  rl_attempted_completion_over = 1; /* no file names */
  rl_completion_append_character = '\0'; /* readline resets it each time */
  return rl_completion_matches(text, completion_next);
}

/* The history file, if HOME is set and the file can be written. */
static void init_readline(lua_State *L) {
  const char *home = getenv("HOME");
  rl_readline_name = RL_PROGNAME;
  rl_catch_signals = 0; /* SIGINT is handled by read_tty and rl_cli_docall */
  completionL = L;
  rl_attempted_completion_function = complete;
  rl_basic_word_break_characters = " \t\n\"'`@$><=;|&{(,+-*/%^~#[]})";
  if (home && *home) {
    size_t len = strlen(home) + sizeof("/" HISTORY_NAME);
    char *path = malloc(len);
    int fd = -1;
    if (path) {
      snprintf(path, len, "%s/%s", home, HISTORY_NAME);
      fd = open(path, O_WRONLY | O_CREAT | O_APPEND, 0600);
    }
    if (fd >= 0) {
      close(fd);
      read_history(path);
      history_path = path;
    } else {
      free(path);
    }
  }
}

static void finish_readline(void) {
  if (history_path) {
    history_truncate_file(history_path, HISTORY_MAX);
    free(history_path);
    history_path = NULL;
  }
}

/* }================================================================== */

/*
** {==================================================================
** Loading and running
** ===================================================================
*/

/* Whether status is a syntax error that ends at "<eof>": more to come. */
static int incomplete(lua_State *L, int status) {
  if (status == LUA_ERRSYNTAX) {
    size_t lmsg;
    const char *msg = lua_tolstring(L, -1, &lmsg);
    if (lmsg >= marklen && strcmp(msg + lmsg - marklen, EOFMARK) == 0) {
      lua_pop(L, 1);
      return 1;
    }
  }
  return 0;
}

/* Prompts, reads a line and pushes it. */
static int pushline(lua_State *L, int firstline) {
  char *b;
  size_t l;
  int r = use_readline ? read_tty(firstline ? PROMPT : PROMPT2, &b) : read_plain(&b);
  if (r != LINE_OK)
    return r;
  l = strlen(b);
  if (l > 0 && b[l - 1] == '\n')
    b[--l] = '\0';
  if (firstline && b[0] == '=') /* as in lua.c, for compatibility with 5.2 */
    lua_pushfstring(L, "return %s", b + 1);
  else
    lua_pushlstring(L, b, l);
  free(b);
  return LINE_OK;
}

/* Tries the line on the stack as 'return <line>;'; leaves the chunk on
   success, else the line. */
static int addreturn(lua_State *L) {
  const char *line = lua_tostring(L, -1);
  const char *retline = lua_pushfstring(L, "return %s;", line);
  int status = luaL_loadbuffer(L, retline, strlen(retline), "=stdin");
  if (status == LUA_OK) {
    lua_remove(L, -2); /* modified line */
    saveline(line);
  } else {
    lua_pop(L, 2); /* result of luaL_loadbuffer and modified line */
  }
  return status;
}

/* Reads lines until the statement is complete; Ctrl-C abandons it. */
static int multiline(lua_State *L) {
  for (;;) {
    size_t len;
    const char *line = lua_tolstring(L, 1, &len);
    int status = luaL_loadbuffer(L, line, len, "=stdin");
    int r;
    if (!incomplete(L, status)) {
      saveline(line);
      return status;
    }
    r = pushline(L, 0);
    if (r == LINE_CANCEL)
      return STATUS_CANCEL;
    if (r == LINE_EOF) { /* report what was incomplete */
      saveline(line);
      return luaL_loadbuffer(L, line, len, "=stdin");
    }
    lua_pushliteral(L, "\n");
    lua_insert(L, -2);
    lua_concat(L, 3);
  }
}

/* Reads a statement; leaves its chunk (or an error message) on the stack. */
static int loadline(lua_State *L) {
  int status, r;
  lua_settop(L, 0);
  r = pushline(L, 1);
  if (r != LINE_OK)
    return r == LINE_EOF ? STATUS_EOF : STATUS_CANCEL;
  if ((status = addreturn(L)) != LUA_OK)
    status = multiline(L);
  lua_remove(L, 1); /* the line */
  return status;
}

/* Prints the values on the stack: by rodlab.repl.show (tables nested and
   sorted), else with the global 'print'. */
static void l_print(lua_State *L) {
  int n = lua_gettop(L);
  if (n > 0) {
    luaL_checkstack(L, LUA_MINSTACK, "too many results to print");
    if (repl_field(L, "show") != LUA_TFUNCTION) {
      lua_pop(L, 1);
      lua_getglobal(L, "print");
    }
    lua_insert(L, 1);
    if (lua_pcall(L, n, 0, 0) != LUA_OK)
      rl_cli_message(NULL, lua_pushfstring(L, "error calling 'print' (%s)", lua_tostring(L, -1)));
  }
}

/* require "rodlab.repl" (the session works without it, as plain Lua), and
   its help as the global 'help' unless the script made one. */
static int load_repl(lua_State *L) {
  lua_getglobal(L, "require");
  lua_pushliteral(L, "rodlab.repl");
  lua_call(L, 1, 1);
  lua_pushvalue(L, -1);
  lua_rawsetp(L, LUA_REGISTRYINDEX, &repl_key);
  if (lua_getglobal(L, "help") == LUA_TNIL) {
    lua_getfield(L, -2, "help");
    lua_setglobal(L, "help");
  }
  return 0;
}

int rl_cli_repl(lua_State *L) {
  struct sigaction ign, oldsa;
  int status, failures = 0;
  use_readline = isatty(0);
  lua_pushcfunction(L, load_repl);
  if (lua_pcall(L, 0, 0, 0) != LUA_OK)
    lua_pop(L, 1);
  if (use_readline) {
    init_readline(L);
    printf(RL_PROGNAME " %s (git %s), %s. Ctrl-C interrupts, Ctrl-D exits.\n",
           RL_VERSION, RL_GIT_REV, LUA_RELEASE);
  }
  /* On a terminal, Ctrl-C between reading and running must not end the
     session; a pipe keeps the default. */
  ign.sa_handler = use_readline ? SIG_IGN : SIG_DFL;
  ign.sa_flags = 0;
  sigemptyset(&ign.sa_mask);
  sigaction(SIGINT, &ign, &oldsa);
  while ((status = loadline(L)) != STATUS_EOF) {
    if (status == STATUS_CANCEL)
      continue;
    if (status == LUA_OK)
      status = rl_cli_docall(L, 0, LUA_MULTRET);
    if (status == LUA_OK) {
      l_print(L);
    } else {
      rl_cli_report(L, NULL, status);
      failures++;
    }
  }
  sigaction(SIGINT, &oldsa, NULL);
  lua_settop(L, 0);
  if (use_readline) {
    putchar('\n');
    finish_readline();
  }
  fflush(stdout);
  return failures;
}

/* }================================================================== */
