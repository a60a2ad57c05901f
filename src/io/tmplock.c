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
#include <stdio.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

int as_tmp_lock(const char *tmp, int *created, char *why, size_t whylen)
{
    *created = 0;
    /* a writer that held the lock renames the file away before it lets
     * go (a PATH.lock's holder unlinks it: util.hold): the descriptor
     * locked may then be another file than the one the name gives now,
     * or none, and the lock is taken again on that one */
    for (int tries = 0; tries < 16; tries++) {
        /* opened as the writer will (for writing), never following a link
         * and never waiting on a FIFO; made only when missing, so that a
         * writer that fails removes only a file it made */
        int fd = open(tmp, O_WRONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
        int made = 0;
        if (fd < 0 && errno == ENOENT) {
            fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK, 0666);
            made = fd >= 0;
            if (fd < 0 && errno == EEXIST) continue; /* made meanwhile by another writer: look again */
        }
        struct stat held, named;
        if (fd < 0) {
            int e = errno;
            if (e == ELOOP || e == ENXIO || e == EISDIR || (lstat(tmp, &named) == 0 && !S_ISREG(named.st_mode)))
                snprintf(why, whylen, "'%s' is in the way (not a regular file)", tmp);
            else snprintf(why, whylen, "'%s': %s", tmp, strerror(e));
            return -1;
        }
        if (fstat(fd, &held) != 0 || !S_ISREG(held.st_mode)) {
            close(fd);
            snprintf(why, whylen, "'%s' is in the way (not a regular file)", tmp);
            return -1;
        }
        if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
            int e = errno;
            close(fd);
            if (e == EWOULDBLOCK) snprintf(why, whylen, "another writer is writing it ('%s' is locked)", tmp);
            else snprintf(why, whylen, "'%s': cannot lock: %s", tmp, strerror(e));
            return -1;
        }
        if (stat(tmp, &named) == 0 && held.st_dev == named.st_dev && held.st_ino == named.st_ino) {
            *created = made;
            return fd;
        }
        close(fd);
    }
    snprintf(why, whylen, "another writer is writing it ('%s' keeps changing)", tmp);
    return -1;
}

FILE *as_tmp_open(const char *tmp, int *lock, char *why, size_t whylen)
{
    int made;
    *lock = as_tmp_lock(tmp, &made, why, whylen);
    if (*lock < 0) return NULL;
    /* written through a copy of the locked descriptor: the stream's close
     * leaves the lock held, and no second open of the name can reach
     * another file */
    int fd = ftruncate(*lock, 0) == 0 ? dup(*lock) : -1;
    FILE *f = fd >= 0 ? fdopen(fd, "wb") : NULL;
    if (!f) {
        snprintf(why, whylen, "'%s': %s", tmp, strerror(errno));
        if (fd >= 0) close(fd);
        if (made) remove(tmp); /* never another's file */
        as_tmp_unlock(*lock);
        *lock = -1;
    }
    return f;
}

void as_tmp_unlock(int fd)
{
    if (fd >= 0) close(fd); /* the lock goes with the last descriptor */
}

/* An output is written to PATH.tmp and renamed onto PATH; a symbolic link
 * at PATH would be replaced by the file, the link lost (checkpoint= a link
 * onto scratch). It is refused, naming the target to give instead: writing
 * through to the target would put the .tmp, its lock and a killed run's
 * rows (resume=) beside another name than the one the user gave. */
int as_output_is_link(const char *path, char *why, size_t whylen)
{
    struct stat st;
    if (lstat(path, &st) != 0 || !S_ISLNK(st.st_mode)) return 0;
    int reached = stat(path, &st) == 0, e = errno;
    if (reached && !S_ISREG(st.st_mode)) return 0; /* a device written through, a folder refused as one */
    char target[512];
    ssize_t n = readlink(path, target, sizeof target - 1);
    if (n < 0) n = 0;
    target[n] = 0;
    const char *state = reached ? "" : e == ELOOP ? ", a loop of links" : e == ENOENT ? ", which is not there" : strerror(e);
    snprintf(why, whylen, "it is a symbolic link (to '%s'%s%s), which writing the output would replace by a file; "
             "name the output by its target", target, !reached && e != ELOOP && e != ENOENT ? ": " : "", state);
    return 1;
}
