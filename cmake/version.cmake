# Writes version.h with the git revision of the source tree at build time
# (configure_file leaves the file untouched when nothing changed).
execute_process(COMMAND git rev-parse --short=12 HEAD
  WORKING_DIRECTORY ${SRC_DIR}
  OUTPUT_VARIABLE RL_GIT_REV OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
execute_process(COMMAND git status --porcelain --untracked-files=no
  WORKING_DIRECTORY ${SRC_DIR}
  OUTPUT_VARIABLE RL_GIT_DIRTY OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT RL_GIT_REV)
  set(RL_GIT_REV "unknown")
elseif(RL_GIT_DIRTY)
  set(RL_GIT_REV "${RL_GIT_REV}-dirty")
endif()
configure_file(${SRC_DIR}/src/version.h.in ${DST} @ONLY)
