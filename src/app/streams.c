/* Standard output and standard error through a writer of the program's
 * own (fopencookie), installed before anything is printed. Our signal
 * handlers do not restart system calls (SA_RESTART is off, so that a
 * signal ends a wait for input at once), so a Ctrl-C that came while a
 * write to a terminal or a pipe was blocked cut the write (EINTR): the C
 * library dropped the bytes and marked the stream failed. On standard
 * output the program then ended with "cannot write standard output" and
 * status 1 after a run that had written everything else; on standard
 * error a message lost a piece. Here a cut write goes on where it
 * stopped, unless the signal ends the program (SIGTERM, SIGHUP: a reader
 * that never reads must not hold it). The first real failure's errno is
 * kept for the message at the end (main.c), which the C library does not
 * keep. */
#include "app.h"

#include <errno.h>
#include <stdio.h>
#include <unistd.h>

/* one standard stream: its file descriptor, the C library's own stream
 * on it (for libedit, which needs a file descriptor), its first failure */
typedef struct std_stream {
    int fd;
    FILE *plain;
    int first_errno;
} std_stream;

static std_stream out = {STDOUT_FILENO, NULL, 0}, err = {STDERR_FILENO, NULL, 0};

static ssize_t stream_write(void *cookie, const char *buf, size_t size)
{
    std_stream *s = cookie;
    size_t done = 0;
    while (done < size) {
        ssize_t w = write(s->fd, buf + done, size - done);
        if (w > 0) {
            done += (size_t)w;
            continue;
        }
        if (w < 0 && errno == EINTR && as_last_signal != SIGTERM && as_last_signal != SIGHUP) continue;
        if (!s->first_errno) s->first_errno = w < 0 ? errno : EIO;
        break;
    }
    return (ssize_t)done; /* short: the stream is marked failed */
}

/* io.stdout:seek on a redirected file works as before */
static int stream_seek(void *cookie, off64_t *pos, int whence)
{
    std_stream *s = cookie;
    off_t at = lseek(s->fd, (off_t)*pos, whence);
    if (at < 0) return -1;
    *pos = at;
    return 0;
}

static int stream_close(void *cookie)
{
    (void)cookie;
    return 0; /* the file descriptor stays open: the C library's own stream holds it */
}

/* The writer on s, buffered in mode, or the C library's own stream (no
 * memory) as before. */
static FILE *open_stream(std_stream *s, FILE *plain, int mode)
{
    s->plain = plain;
    FILE *f = fopencookie(s, "w", (cookie_io_functions_t){NULL, stream_write, stream_seek, stream_close});
    if (!f) return plain;
    setvbuf(f, NULL, mode, BUFSIZ);
    return f;
}

void as_std_streams_install(void)
{
    /* the C library's buffering: output by lines to a terminal, else in
     * blocks; error unbuffered, so that a message is out before what
     * follows it */
    stdout = open_stream(&out, stdout, isatty(STDOUT_FILENO) ? _IOLBF : _IOFBF);
    stderr = open_stream(&err, stderr, _IONBF);
}

FILE *as_stdout_plain(void) { return out.plain ? out.plain : stdout; }
FILE *as_stderr_plain(void) { return err.plain ? err.plain : stderr; }
int as_stdout_errno(void) { return out.first_errno; }
