/* The file system and the few system calls of the Lua library
 * (lua/activeshell/util.lua): what a name is (kinds, link_refused,
 * file_id, isatty), a file's data made durable (fsync, replace), folders
 * made and removed (mkdir, remove_tree), the .tmp lock of an output, a
 * file's FNV-1a as it is written, a program on PATH, a signal to a
 * process (kill). Asked of the system directly, never of a child process:
 * system() ignores SIGINT while its child runs, so a Ctrl-C at that moment
 * was lost (or killed the child and read as a failure). */
#include "activeshell.h"
#include "internal.h"
#include "lua_shell.h"

#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <lauxlib.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* A file name at stack index i, not empty and without a NUL inside: the
 * system would see the shorter name before the NUL, and write there (a
 * file the script never named, replaced). A string only: a number was
 * made one (s:save(42) wrote a file named 42). Refused as a usage error,
 * one line at the script's line (it printed a traceback, exit 1). */
const char *as_lua_check_path(lua_State *L, int i, const char *what)
{
    size_t n;
    if (lua_type(L, i) != LUA_TSTRING)
        as_lua_usagef(L, "%s: a file name is required (string expected, got %s)", what,
                      lua_isnone(L, i) ? "no value" : luaL_typename(L, i));
    const char *path = lua_tolstring(L, i, &n);
    if (!n) as_lua_usagef(L, "%s: a file name is required (got an empty string)", what);
    if (strlen(path) != n) as_lua_usagef(L, "%s: a file name cannot contain a NUL byte ('%s\\0...')", what, path);
    return path;
}

/* What stat(2) says the name is, following links as test(1) does:
 * "directory", "file", "fifo", "char", "block", "socket", "other", or
 * false when nothing (reachable) is there. Nothing is opened, so a FIFO
 * never blocks. */
static void push_kind(lua_State *L, const char *path)
{
    struct stat st;
    if (stat(path, &st) != 0) {
        lua_pushboolean(L, 0);
        return;
    }
    const char *k = S_ISDIR(st.st_mode)    ? "directory"
                    : S_ISREG(st.st_mode)  ? "file"
                    : S_ISFIFO(st.st_mode) ? "fifo"
                    : S_ISCHR(st.st_mode)  ? "char"
                    : S_ISBLK(st.st_mode)  ? "block"
                    : S_ISSOCK(st.st_mode) ? "socket"
                                           : "other";
    lua_pushstring(L, k);
}

/* core.kinds(a [, b]) -> the kinds of a and b */
static int l_kinds(lua_State *L)
{
    int two = !lua_isnoneornil(L, 2);
    const char *a = as_lua_check_path(L, 1, "kinds"), *b = two ? as_lua_check_path(L, 2, "kinds") : NULL;
    push_kind(L, a);
    if (two) push_kind(L, b);
    return 1 + two;
}

/* core.link_refused(path) -> nil, or why path is refused as an output:
 * a symbolic link that the atomic writer would replace (io/tmplock.c) */
static int l_link_refused(lua_State *L)
{
    const char *path = as_lua_check_path(L, 1, "link_refused");
    char why[768];
    if (as_output_is_link(path, why, sizeof why)) lua_pushstring(L, why);
    else lua_pushnil(L);
    return 1;
}

/* core.file_id(path) -> "dev:inode" of what the name reaches (links
 * followed), or nil: one file under any spelling (a relative or absolute
 * name, a linked folder). */
static int l_file_id(lua_State *L)
{
    const char *path = as_lua_check_path(L, 1, "file_id");
    struct stat st;
    if (stat(path, &st) != 0) {
        lua_pushnil(L);
        return 1;
    }
    lua_pushfstring(L, "%d:%I", (int)st.st_dev, (lua_Integer)st.st_ino);
    return 1;
}

/* core.fsync(path) -> true, or nil and the system's reason: the file's
 * data on the disk (a regular file only: a device or FIFO is never
 * opened here). */
static int l_fsync(lua_State *L)
{
    const char *path = as_lua_check_path(L, 1, "fsync");
    struct stat st;
    int found = stat(path, &st) == 0;
    if (!found || !S_ISREG(st.st_mode)) {
        lua_pushnil(L);
        lua_pushstring(L, found ? "not a regular file" : strerror(errno));
        return 2;
    }
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    int rc = fd < 0 ? -1 : fsync(fd);
    int e = errno;
    if (fd >= 0) close(fd);
    if (rc != 0) {
        lua_pushnil(L);
        lua_pushstring(L, strerror(e));
        return 2;
    }
    lua_pushboolean(L, 1);
    return 1;
}

/* core.replace(path, text [, empty]) -> true, or nil and the system's
 * reason: path becomes a file holding text, atomically: text is written
 * to a new file beside it (mkstemp(3), never another's), every write
 * checked, synced, then renamed onto path and the folder synced; a
 * failure removes the new file and leaves path as it was (but emptied
 * first with empty: its bytes are worth nothing, and their room on a full
 * disk is text's). The caller holds path's lock (io/tmplock.c) when path
 * is an output's .tmp: the rename puts an unlocked file at the name, which
 * the next writer locks as usual. */
static int l_replace(lua_State *L)
{
    const char *path = as_lua_check_path(L, 1, "replace");
    size_t len;
    const char *text = as_lua_arg_string(L, 2, "the text", &len);
    if (lua_toboolean(L, 3)) {
        int tfd = open(path, O_WRONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
        if (tfd >= 0) {
            struct stat st;
            if (fstat(tfd, &st) == 0 && S_ISREG(st.st_mode)) (void)!ftruncate(tfd, 0);
            close(tfd);
        }
    }
    size_t n = strlen(path) + sizeof ".XXXXXX";
    char *tmp = lua_newuserdatauv(L, n, 0);
    snprintf(tmp, n, "%s.XXXXXX", path);
    int fd = mkostemp(tmp, O_CLOEXEC);
    int e = 0;
    if (fd < 0) e = errno;
    else {
        mode_t mask = umask(0);
        umask(mask);
        if (fchmod(fd, 0666 & ~mask) != 0) e = errno;
        for (size_t done = 0; !e && done < len;) {
            ssize_t w = write(fd, text + done, len - done);
            if (w < 0 && errno == EINTR) continue;
            if (w <= 0) e = w < 0 ? errno : EIO;
            else done += (size_t)w;
        }
        if (!e && fsync(fd) != 0 && errno != EINVAL) e = errno;
        if (close(fd) != 0 && !e) e = errno;
        if (!e && rename(tmp, path) != 0) e = errno;
        if (e) unlink(tmp);
    }
    if (e) {
        lua_pushnil(L);
        lua_pushstring(L, strerror(e));
        return 2;
    }
    /* the rename on the disk too */
    size_t k = strlen(path);
    while (k > 0 && path[k - 1] != '/') k--;
    char *dir = lua_newuserdatauv(L, k + 2, 0);
    if (k == 0) strcpy(dir, ".");
    else {
        memcpy(dir, path, k);
        dir[k] = 0;
    }
    int dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
        fsync(dfd);
        close(dfd);
    }
    lua_pushboolean(L, 1);
    return 1;
}

/* core.mkdir(path): creates the folder and its parents (as mkdir -p);
 * no shell is involved, so any name is safe. */
static int l_mkdir(lua_State *L)
{
    const char *path = as_lua_check_path(L, 1, "mkdir");
    size_t n = strlen(path);
    char *buf = lua_newuserdatauv(L, n + 1, 0);
    memcpy(buf, path, n + 1);
    for (size_t i = 1; i <= n; i++) {
        if (buf[i] != '/' && buf[i] != 0) continue;
        char c = buf[i];
        buf[i] = 0;
        struct stat st;
        if (mkdir(buf, 0777) != 0 && errno != EEXIST)
            return luaL_error(L, "cannot create folder '%s': %s", buf, strerror(errno));
        if (stat(buf, &st) != 0 || !S_ISDIR(st.st_mode))
            return luaL_error(L, "cannot create folder '%s': %s", buf, "not a folder");
        buf[i] = c;
    }
    return 0;
}

static int l_isatty(lua_State *L)
{
    lua_Integer fd = as_lua_opt_arg_integer(L, 1, "the file descriptor", 2);
    if (fd < 0 || fd > 1024) as_lua_arg_error(L, 1, "the file descriptor", "must be in 0..1024");
    lua_pushboolean(L, isatty((int)fd));
    return 1;
}

/* core.lock(tmp) -> lock, made, or nil, reason: the lock of an output's
 * temporary file (io/tmplock.c), for the library's writers, so that two
 * programs given one output never write into one file; made says that
 * the lock made tmp (so a writer that fails removes only its own file).
 * The reason names tmp. lock:release() gives it back (so do the
 * collector and <close>). */
#define LOCK_MT "activeshell.lock"

/* A lock; one whose file is to go at the exit (lock:remove_at_exit, a
 * PATH.lock of util.hold) is in the list `at_exit` until its release, so
 * that a program that leaves by os.exit without closing its state (no
 * collection runs) removes its lock files as its release would (they
 * were left, as a killed program's). The fd is the first member: the
 * functions below read it as an int. */
typedef struct held {
    int fd;
    char *remove_at_exit;
    struct held *prev, *next;
} held;
static held *at_exit;

static void unlist(held *h)
{
    if (!h->remove_at_exit) return;
    if (h->prev) h->prev->next = h->next;
    else at_exit = h->next;
    if (h->next) h->next->prev = h->prev;
    free(h->remove_at_exit);
    h->remove_at_exit = NULL;
    h->prev = h->next = NULL;
}

/* path is the file fd holds (device and inode, links not followed), a
 * regular file, and empty: then it is removed (lock:remove) */
static int remove_held(int fd, const char *path)
{
    struct stat st, named;
    return fd >= 0 && fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size == 0 && lstat(path, &named) == 0 &&
           st.st_dev == named.st_dev && st.st_ino == named.st_ino && unlink(path) == 0;
}

/* at the exit, the locks still held: their files go, while still locked
 * (their descriptors close with the process) */
static void remove_at_exit(void)
{
    for (held *h = at_exit; h; h = h->next) (void)remove_held(h->fd, h->remove_at_exit);
}

static int l_lock(lua_State *L)
{
    const char *path = as_lua_check_path(L, 1, "lock");
    held *h = lua_newuserdatauv(L, sizeof *h, 0); /* made first: no descriptor is lost to a memory error */
    memset(h, 0, sizeof *h);
    h->fd = -1;
    int *fd = &h->fd;
    luaL_setmetatable(L, LOCK_MT);
    char why[512];
    int made;
    *fd = as_tmp_lock(path, &made, why, sizeof why);
    if (*fd >= 0) {
        lua_pushboolean(L, made);
        return 2;
    }
    lua_pushnil(L);
    lua_pushstring(L, why);
    return 2;
}

static int l_lock_release(lua_State *L)
{
    held *h = as_lua_arg_udata(L, 1, LOCK_MT, "the lock");
    unlist(h);
    as_tmp_unlock(h->fd);
    h->fd = -1;
    return 0;
}

/* lock:remove_at_exit(path): path (the lock's own file, as lock:remove
 * takes it) is removed at the program's exit if the lock is still held
 * then, with lock:remove's checks */
static int l_lock_remove_at_exit(lua_State *L)
{
    held *h = as_lua_arg_udata(L, 1, LOCK_MT, "the lock");
    const char *path = as_lua_check_path(L, 2, "lock:remove_at_exit");
    if (h->fd < 0) return luaL_error(L, "lock:remove_at_exit: the lock was released");
    char *copy = strdup(path);
    if (!copy) return luaL_error(L, "not enough memory");
    static int registered;
    if (!registered && atexit(remove_at_exit) != 0) {
        free(copy);
        return luaL_error(L, "lock:remove_at_exit: atexit failed");
    }
    registered = 1;
    unlist(h);
    h->remove_at_exit = copy;
    h->next = at_exit;
    if (at_exit) at_exit->prev = h;
    at_exit = h;
    return 0;
}

/* lock:remove(path) -> true when path was removed: path is the file this
 * lock holds (its device and inode, links not followed), a regular file,
 * and empty (a lock file as the library makes them: one with bytes is
 * someone's, kept). Called while the lock is held, before its release:
 * another program that opened the name meanwhile and locks the unlinked
 * file after the release finds the name gone or another file
 * (as_tmp_lock compares them) and takes the lock again, so one lock file
 * left by a killed program is removed by the next run that holds it, and
 * none stays after a run. */
static int l_lock_remove(lua_State *L)
{
    int *fd = as_lua_arg_udata(L, 1, LOCK_MT, "the lock");
    const char *path = as_lua_check_path(L, 2, "lock:remove");
    lua_pushboolean(L, remove_held(*fd, path));
    return 1;
}

/* lock:truncate(n) -> true, or nil and the system's reason: the locked
 * file cut to its first n bytes (util.open's keep: a killed run's rows
 * kept, what followed them dropped at the first write after them). */
static int l_lock_truncate(lua_State *L)
{
    int *fd = as_lua_arg_udata(L, 1, LOCK_MT, "the lock");
    lua_Integer n = as_lua_arg_integer(L, 2, "the size");
    if (n < 0) as_lua_arg_error(L, 2, "the size", "must be at least 0");
    if (*fd < 0 || ftruncate(*fd, (off_t)n) != 0) {
        lua_pushnil(L);
        lua_pushstring(L, *fd < 0 ? "the lock was released" : strerror(errno));
        return 2;
    }
    lua_pushboolean(L, 1);
    return 1;
}

/* core.fnv1a(text [, h]) -> the FNV-1a 64 of text (as the checkpoint's
 * checksum, as_checksum), as an integer; given h, the hash of the bytes
 * h was of followed by text (so a file's hash is made as it is written). */
static int l_fnv1a(lua_State *L)
{
    size_t n;
    const unsigned char *p = (const unsigned char *)as_lua_arg_string(L, 1, "the text", &n);
    uint64_t h = (uint64_t)as_lua_opt_arg_integer(L, 2, "the hash so far", (lua_Integer)0xcbf29ce484222325ULL);
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 0x100000001b3ULL;
    }
    lua_pushinteger(L, (lua_Integer)h);
    return 1;
}

/* core.find_program(name) -> the path of the program name on PATH (a
 * regular file that may be executed; a name with a '/' is looked at
 * itself), or nil. Asked of the system, not of a shell's `command -v`:
 * system() ignores SIGINT while its child runs (a SIGINT to the program
 * was lost), and a Ctrl-C to the terminal's group killed the shell, which
 * read as the program missing ("xargs is not installed"). */
static int is_program(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode) && access(path, X_OK) == 0;
}

static int l_find_program(lua_State *L)
{
    const char *name = as_lua_check_path(L, 1, "find_program");
    if (strchr(name, '/')) {
        if (is_program(name)) lua_pushstring(L, name);
        else lua_pushnil(L);
        return 1;
    }
    const char *path = getenv("PATH");
    if (!path) path = "/usr/local/bin:/usr/bin:/bin";
    luaL_Buffer b;
    for (const char *p = path;; p++) {
        const char *end = strchr(p, ':');
        size_t n = end ? (size_t)(end - p) : strlen(p);
        luaL_buffinit(L, &b);
        if (n) luaL_addlstring(&b, p, n);
        else luaL_addchar(&b, '.'); /* an empty entry is the current folder */
        luaL_addchar(&b, '/');
        luaL_addstring(&b, name);
        luaL_pushresult(&b);
        if (is_program(lua_tostring(L, -1))) return 1;
        lua_pop(L, 1);
        if (!end) break;
        p = end;
    }
    lua_pushnil(L);
    return 1;
}

/* core.remove_tree(path) -> true, or nil and the system's reason: path
 * and all it holds removed, links not followed (rm -rf without a child
 * process: a SIGINT while rm ran was lost, and a Ctrl-C killed rm and
 * left the folder). Nothing there is true. */
static int remove_one(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)st, (void)flag, (void)ftw;
    return remove(path) != 0 && errno != ENOENT ? errno : 0;
}

static int l_remove_tree(lua_State *L)
{
    const char *path = as_lua_check_path(L, 1, "remove_tree");
    struct stat st;
    if (lstat(path, &st) != 0 && errno == ENOENT) {
        lua_pushboolean(L, 1);
        return 1;
    }
    int e = nftw(path, remove_one, 16, FTW_DEPTH | FTW_PHYS);
    if (e != 0) {
        lua_pushnil(L);
        lua_pushstring(L, strerror(e > 0 ? e : errno));
        return 2;
    }
    lua_pushboolean(L, 1);
    return 1;
}

/* core.kill(pid, sig) -> true, or nil and the system's reason: kill(2)
 * with sig "TERM", "KILL" or "0" (pid < 0: a process group), without a
 * child process (os.execute's system() ignores SIGINT meanwhile). */
static int l_kill(lua_State *L)
{
    lua_Integer pid = as_lua_arg_integer(L, 1, "the process id");
    static const char *const names[] = {"TERM", "KILL", "0", NULL};
    static const int sigs[] = {SIGTERM, SIGKILL, 0};
    int sig = sigs[as_lua_check_choice(L, 2, "signal", names)];
    if (pid == 0 || pid == -1 || pid <= -((lua_Integer)1 << 31) || pid >= ((lua_Integer)1 << 31))
        as_lua_arg_error(L, 1, "the process id", "must be a process or group id (not 0 or -1)");
    if (kill((pid_t)pid, sig) != 0) {
        lua_pushnil(L);
        lua_pushstring(L, strerror(errno));
        return 2;
    }
    lua_pushboolean(L, 1);
    return 1;
}

void as_lua_register_files(lua_State *L, int mod)
{
    static const luaL_Reg fns[] = {{"kinds", l_kinds}, {"link_refused", l_link_refused}, {"file_id", l_file_id}, {"fsync", l_fsync}, {"replace", l_replace}, {"fnv1a", l_fnv1a}, {"mkdir", l_mkdir},
                                   {"isatty", l_isatty}, {"lock", l_lock},
                                   {"find_program", l_find_program}, {"remove_tree", l_remove_tree}, {"kill", l_kill}, {NULL, NULL}};
    for (const luaL_Reg *r = fns; r->name; r++) {
        lua_pushcfunction(L, r->func);
        lua_setfield(L, mod, r->name);
    }
    if (luaL_newmetatable(L, LOCK_MT)) {
        lua_pushcfunction(L, l_lock_release);
        lua_setfield(L, -2, "__gc");
        lua_pushcfunction(L, l_lock_release);
        lua_setfield(L, -2, "__close");
        lua_createtable(L, 0, 4);
        lua_pushcfunction(L, l_lock_release);
        lua_setfield(L, -2, "release");
        lua_pushcfunction(L, l_lock_remove_at_exit);
        lua_setfield(L, -2, "remove_at_exit");
        lua_pushcfunction(L, l_lock_remove);
        lua_setfield(L, -2, "remove");
        lua_pushcfunction(L, l_lock_truncate);
        lua_setfield(L, -2, "truncate");
        lua_setfield(L, -2, "__index");
        lua_pushliteral(L, "activeshell.lock");
        lua_setfield(L, -2, "__metatable");
    }
    lua_pop(L, 1);
}
