/* Standard output through a writer of the program's own (fopencookie),
 * installed before anything is printed. Our signal handlers do not
 * restart system calls (SA_RESTART is off, so that a signal ends a wait
 * for input at once), so a Ctrl-C that came while a write to a terminal or
 * a pipe was blocked cut the write (EINTR): the C library dropped the
 * bytes and marked the stream failed, and the program ended with "cannot
 * write standard output" and status 1 after a run that had written
 * everything else. Here a cut write goes on where it stopped, unless the
 * signal ends the program (SIGTERM, SIGHUP: a reader that never reads
 * must not hold it). The first real failure's errno is kept for the
 * message at the end (main.c), which the C library does not keep. */
#include "app.h"

#include <errno.h>
#include <stdio.h>
#include <unistd.h>

static int first_errno;
static FILE *plain_stdout; /* the C library's own, for libedit (it needs the file descriptor) */

static ssize_t out_write(void *cookie, const char *buf, size_t size)
{
    (void)cookie;
    size_t done = 0;
    while (done < size) {
        ssize_t w = write(STDOUT_FILENO, buf + done, size - done);
        if (w > 0) {
            done += (size_t)w;
            continue;
        }
        if (w < 0 && errno == EINTR && as_last_signal != SIGTERM && as_last_signal != SIGHUP) continue;
        if (!first_errno) first_errno = w < 0 ? errno : EIO;
        break;
    }
    return (ssize_t)done; /* short: the stream is marked failed */
}

/* io.stdout:seek on a redirected file works as before */
static int out_seek(void *cookie, off64_t *pos, int whence)
{
    (void)cookie;
    off_t at = lseek(STDOUT_FILENO, (off_t)*pos, whence);
    if (at < 0) return -1;
    *pos = at;
    return 0;
}

static int out_close(void *cookie)
{
    (void)cookie;
    return 0; /* file descriptor 1 stays open: the C library's own stdout holds it */
}

void as_stdout_install(void)
{
    plain_stdout = stdout;
    FILE *f = fopencookie(NULL, "w", (cookie_io_functions_t){NULL, out_write, out_seek, out_close});
    if (!f) return; /* (no memory) the C library's own, as before */
    /* the C library's buffering: by lines to a terminal, else in blocks */
    setvbuf(f, NULL, isatty(STDOUT_FILENO) ? _IOLBF : _IOFBF, BUFSIZ);
    stdout = f;
}

FILE *as_stdout_plain(void) { return plain_stdout ? plain_stdout : stdout; }
int as_stdout_errno(void) { return first_errno; }
