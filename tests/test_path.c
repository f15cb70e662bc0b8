/* The path gate (util/path.h) and the run lock (util/lock.h), in a
   directory of the test's own. */
#define _XOPEN_SOURCE 700 /* mkdtemp, realpath, symlink */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "check.h"
#include "util/lock.h"
#include "util/path.h"

static int gate(const char *path, const char *root, rl_err *e) {
  return rl_path_check(path, strlen(path), root, "the test's directory", e);
}

int main(void) {
  char tmpl[] = "/tmp/rodlab-test-path-XXXXXX", root[PATH_MAX], p[PATH_MAX + 64];
  if (!mkdtemp(tmpl) || !realpath(tmpl, root)) return perror("mkdtemp"), 1;
  rl_err e;
  CHECK(rl_path_check("", 0, NULL, "x", &e) == RL_EINVAL && strstr(e.msg, "empty"), "%s", e.msg);
  CHECK(rl_path_check("a\0b", 3, NULL, "x", &e) == RL_EINVAL && strstr(e.msg, "NUL"), "%s", e.msg);
  CHECK(rl_path_check("/etc/passwd", 11, NULL, "x", &e) == RL_OK, "no root: any name");
  /* below the root: existing or not, a folder that does not exist yet */
  snprintf(p, sizeof p, "%s/out.h5", root);
  CHECK(gate(p, root, &e) == RL_OK, "%s", e.msg);
  snprintf(p, sizeof p, "%s/new/dir/out.h5", root);
  CHECK(gate(p, root, &e) == RL_OK, "%s", e.msg);
  CHECK(gate(root, root, &e) == RL_OK, "the root itself");
  /* outside: absolute, climbing, by a link, by a dangling link */
  CHECK(gate("/etc/passwd", root, &e) == RL_EINVAL && strstr(e.msg, "outside the test's"),
        "%s", e.msg);
  snprintf(p, sizeof p, "%s/../x.h5", root);
  CHECK(gate(p, root, &e) == RL_EINVAL, "'..' out of the root");
  snprintf(p, sizeof p, "%s/new/../../x.h5", root);
  CHECK(gate(p, root, &e) == RL_EINVAL, "'..' through a folder that does not exist");
  snprintf(p, sizeof p, "%s/out", root);
  CHECK(symlink("/etc", p) == 0, "symlink");
  snprintf(p, sizeof p, "%s/out/passwd", root);
  CHECK(gate(p, root, &e) == RL_EINVAL, "through a link to /etc");
  snprintf(p, sizeof p, "%s/dangling", root);
  CHECK(symlink("/nonexistent-rodlab-target", p) == 0, "symlink");
  CHECK(gate(p, root, &e) == RL_EINVAL, "a dangling link");
  /* a root that is a prefix of a sibling's name is not the sibling's root */
  char sibling[PATH_MAX + 8];
  snprintf(sibling, sizeof sibling, "%sx/f", root);
  CHECK(gate(sibling, root, &e) == RL_EINVAL, "'%s' is not below '%s'", sibling, root);

  /* the run lock: one run shares it, another is refused and told who */
  snprintf(p, sizeof p, "%s/lock", root);
  int fd1 = -1, fd2 = -1, fd3 = -1;
  long long holder = -1;
  CHECK(rl_lock_run(p, 7, &fd1, &holder, &e) == RL_OK && holder == 0, "%s", e.msg);
  CHECK(rl_lock_run(p, 7, &fd2, &holder, &e) == RL_OK, "the same run again: %s", e.msg);
  CHECK(rl_lock_run(p, 8, &fd3, &holder, &e) == RL_EIO && holder == 7, "another run: %lld %s",
        holder, e.msg);
  CHECK(rl_lock_run(p, 0, &fd3, &holder, &e) == RL_EINVAL, "run id 0");
  close(fd1);
  close(fd2);
  CHECK(rl_lock_run(p, 8, &fd3, &holder, &e) == RL_OK, "free once let go: %s", e.msg);
  close(fd3);

  char cmd[PATH_MAX + 16];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", root);
  if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", root);
  return check_report("test_path");
}
