/* os.execute as Lua's own (loslib.c, 5.4: the same arguments and results),
 * but without system(3), which ignores SIGINT in the program while its
 * child runs: a Ctrl-C during a script's os.execute killed the child and
 * never reached the program, so the run went on, and a SIGINT sent to the
 * program alone was lost. Here the program's handler sees every signal
 * (signals.c): a run stops at its next step boundary after the command,
 * as after a Ctrl-C anywhere else. The program waits for the command to
 * end, as system() does, whatever the signal: passed on to the shell
 * alone, a signal would leave the shell's own children running. */
#include "app.h"
#include "lua_shell.h"

#include <errno.h>
#include <lauxlib.h>
#include <spawn.h>
#include <sys/types.h>
#include <sys/wait.h>

extern char **environ;

/* Runs cmd with /bin/sh -c, as system() does: the wait status, or -1 with
 * errno set when it could not be waited for. */
static int run_shell(const char *cmd)
{
    char *argv[] = {"sh", "-c", (char *)cmd, NULL};
    pid_t pid;
    int e = posix_spawn(&pid, "/bin/sh", NULL, NULL, argv, environ);
    if (e) {
        errno = 0;
        return W_EXITCODE(127, 0); /* system()'s answer: as a shell that could not run it */
    }
    int status;
    while (waitpid(pid, &status, 0) < 0) /* a signal (EINTR): the handler saw it; wait on */
        if (errno != EINTR) return -1;
    errno = 0;
    return status;
}

int as_os_execute(lua_State *L)
{
    const char *cmd = as_lua_opt_arg_string(L, 1, "the command", NULL, NULL);
    if (!cmd) { /* is a shell there? */
        lua_pushboolean(L, run_shell("exit 0") == 0);
        return 1;
    }
    return luaL_execresult(L, run_shell(cmd));
}
