/* The lock of an output's temporary file. Every writer of an output
 * (checkpoints, exports, VTK, and the Lua library's CSVs, rows and
 * pictures) writes PATH.tmp and renames it onto PATH. Two programs given
 * the same output would write into one PATH.tmp at once, and the first
 * rename would publish a mix of both (the second then writes on into the
 * published file). Each writer therefore holds an exclusive flock(2) on
 * PATH.tmp from before it is truncated until after its rename; a second
 * writer finds it held and is refused, nothing written. A writer that was
 * killed holds nothing (the system drops its locks), so its leftover .tmp
 * never blocks the next run. */
#include "activeshell.h"
#include "internal.h"

#include <errno.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

int as_tmp_lock(const char *tmp)
{
    /* a writer that held the lock renames the file away before it lets
     * go: the descriptor locked may then be another file than the one
     * the name gives now, and the lock is taken again on that one */
    for (int tries = 0; tries < 16; tries++) {
        int fd = open(tmp, O_RDONLY | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0666);
        if (fd < 0) return -1;
        if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
            int e = errno == EWOULDBLOCK ? EWOULDBLOCK : errno;
            close(fd);
            errno = e;
            return -1;
        }
        struct stat held, named;
        if (fstat(fd, &held) == 0 && stat(tmp, &named) == 0 && held.st_dev == named.st_dev &&
            held.st_ino == named.st_ino)
            return fd;
        close(fd);
    }
    errno = EWOULDBLOCK;
    return -1;
}

void as_tmp_unlock(int fd)
{
    if (fd >= 0) close(fd); /* the lock goes with the last descriptor */
}
