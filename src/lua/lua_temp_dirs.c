/* The program's temporary folders (util.temp_dir: a sweep's points, the
 * scripts' scratch): made by mkdtemp(3) with an owner record, so that one
 * a killed program left (SIGKILL, the OOM killer: nothing of its own can
 * run then) is known for one by the next program.
 *
 *   core.temp_dir([mt]) -> a new folder $TMPDIR/activeshell.XXXXXX (or /tmp),
 *       holding OWNER: this process's id, its start time, the boot, the
 *       host and the process id namespace; one still holding that record
 *       at the exit is removed then (an os.exit without closing the
 *       state runs no <close> and no __gc: the folder stayed); given a
 *       metatable, {path = folder} with it (owned, below)
 *   core.temp_dir_keep(path)      the folder is the caller's to name: its
 *       record goes, so that no later program removes it
 *   core.stale_temp_dirs() -> the folders left by a program gone: this
 *       user's activeshell.XXXXXX under $TMPDIR whose record names one that
 *       is gone (on this host and in this namespace: no such process, or
 *       another one since under the same id, or another boot). A folder
 *       without a record (kept, or not made by temp_dir), of another host
 *       or namespace, or whose owner may be alive is never listed. What to
 *       do with them is the caller's (sweep.lua: they may hold results).
 *   core.temp_file([suffix [, mt]]) -> a new empty file
 *       $TMPDIR/activeshell-XXXXXX<suffix> (or /tmp), made by mkstemps(3):
 *       the name is this program's alone from its making (plot.lua's
 *       scratch files; os.tmpname's name plus a suffix could be another's);
 *       given a metatable, {path = file} with it (owned, below); an
 *       owned one still there at the exit (the same file: its device and
 *       inode, this process) is removed then, as a folder is
 *   core.temp_file_forget(path)   the file is not removed at the exit
 *       (kept: the caller's; or removed already, its name free for another)
 *
 * Owned: the object is made, its metatable set, before the file or folder
 * is, so that no Lua instruction runs between the making and the owner
 * (util.temp_dir's and util.temp_file's __gc removes it): a second
 * signal's stop at the function's return, where the name was a string
 * not yet the caller's, left the empty file or folder behind. */
#include "lua_shell.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <lauxlib.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define OWNER ".activeshell-owner"
#define PREFIX "activeshell."

const char *as_lua_temp_base(void)
{
    const char *base = getenv("TMPDIR");
    return base && *base ? base : "/tmp";
}

int as_lua_push_temp_file(lua_State *L, const char *stem, const char *suffix)
{
    lua_pushfstring(L, "%s/%sXXXXXX%s", as_lua_temp_base(), stem, suffix);
    char *buf = lua_newuserdatauv(L, lua_rawlen(L, -1) + 1, 0);
    strcpy(buf, lua_tostring(L, -2));
    int fd = mkstemps(buf, (int)strlen(suffix));
    if (fd < 0) {
        int e = errno;
        lua_pop(L, 2);
        return e;
    }
    close(fd);
    lua_pushstring(L, buf);
    lua_replace(L, -3); /* the name where the template was, the buffer dropped */
    lua_pop(L, 1);
    return 0;
}

/* up to n - 1 bytes of a small file (under /proc), 0-terminated; 0 if unread */
static int read_small(const char *path, char *buf, size_t n)
{
    int fd = open(path, O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0) return 0;
    ssize_t r = read(fd, buf, n - 1);
    close(fd);
    if (r <= 0) return 0;
    buf[r] = 0;
    return 1;
}

/* the start time of process pid (clock ticks after boot, /proc/PID/stat's
 * 22nd field), 0 if unknown */
static unsigned long long start_time(long pid)
{
    char path[64], buf[1024];
    snprintf(path, sizeof path, "/proc/%ld/stat", pid);
    if (!read_small(path, buf, sizeof buf)) return 0;
    const char *p = strrchr(buf, ')'); /* the name before it may hold spaces */
    if (!p) return 0;
    unsigned long long t = 0;
    /* after ") ": state, then fields 4 .. 21, then the start time */
    if (sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %*u %*u %*d %*d %*d %*d %*d %*d %llu", &t) != 1)
        return 0;
    return t;
}

/* where a process id means something: the boot, the host (a $TMPDIR on a
 * shared file system is seen from several) and the process id namespace
 * (containers sharing /tmp); "unknown" where unknown */
typedef struct place {
    char boot[64], host[256], ns[64];
} place;

static void here(place *p)
{
    if (!read_small("/proc/sys/kernel/random/boot_id", p->boot, sizeof p->boot)) strcpy(p->boot, "unknown");
    p->boot[strcspn(p->boot, "\n")] = 0;
    if (gethostname(p->host, sizeof p->host) != 0 || !*p->host) strcpy(p->host, "unknown");
    p->host[sizeof p->host - 1] = 0;
    p->host[strcspn(p->host, " \n")] = 0;
    ssize_t n = readlink("/proc/self/ns/pid", p->ns, sizeof p->ns - 1);
    if (n <= 0) strcpy(p->ns, "unknown");
    else p->ns[n] = 0;
}

static int owner_record(char *rec, size_t n)
{
    place p;
    here(&p);
    return snprintf(rec, n, "pid=%ld start=%llu boot=%s host=%s ns=%s\n", (long)getpid(),
                    start_time((long)getpid()), p.boot, p.host, p.ns);
}

/* The folders and owned files this process made, for the exit: a folder
 * is removed then only while it holds this process's record (not kept,
 * not removed already and made again by another, and not a forked
 * child's parent's); a file only while it is the same file (a name
 * removed and made again is another's) and this is the process that made
 * it (not a forked child). */
typedef struct made_entry {
    struct made_entry *next;
    int is_file;
    dev_t dev; /* (a file's) */
    ino_t ino;
    pid_t pid;
    char path[];
} made_entry;
static made_entry *made;

static int remove_one(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)st, (void)flag, (void)ftw;
    remove(path);
    return 0;
}

static void remove_at_exit(void)
{
    char mine[512], rec[512], path[4096 + sizeof OWNER];
    struct stat st;
    owner_record(mine, sizeof mine);
    for (made_entry *m = made; m; m = m->next) {
        if (m->is_file) {
            if (m->pid == getpid() && lstat(m->path, &st) == 0 && st.st_dev == m->dev && st.st_ino == m->ino)
                unlink(m->path);
            continue;
        }
        snprintf(path, sizeof path, "%s/" OWNER, m->path);
        if (read_small(path, rec, sizeof rec) && !strcmp(rec, mine)) nftw(m->path, remove_one, 16, FTW_DEPTH | FTW_PHYS);
    }
}

/* (an entry that cannot be made leaves the folder or file to its <close>
 * or __gc alone, as before) */
static void remember(const char *path, int is_file)
{
    static int registered;
    struct stat st;
    if (is_file && lstat(path, &st) != 0) return;
    if (!registered) registered = atexit(remove_at_exit) == 0;
    made_entry *m = malloc(sizeof *m + strlen(path) + 1);
    if (!m) return;
    strcpy(m->path, path);
    m->is_file = is_file, m->pid = getpid();
    if (is_file) m->dev = st.st_dev, m->ino = st.st_ino;
    m->next = made;
    made = m;
}

/* The owner object {path = nil} with the metatable at index mt, pushed
 * (0: none asked for, nothing pushed); its path is set by set_owned. */
static int push_owner(lua_State *L, int mt)
{
    if (!lua_istable(L, mt)) return 0;
    lua_createtable(L, 0, 1);
    lua_pushvalue(L, mt);
    lua_setmetatable(L, -2);
    return 1;
}

/* the name on the top into the owner below it, which is left as the
 * result; raw, so that no Lua code runs between the making and the owner
 * (a metatable's __newindex raised there, the name never the caller's, or
 * kept it elsewhere). The metatable may be any table: the owner is the
 * caller's object, and the file or folder is removed at the exit all the
 * same (remember), so a foreign one harms nothing but the caller's own
 * removal of it. */
static void set_owned(lua_State *L)
{
    lua_pushliteral(L, "path");
    lua_insert(L, -2);
    lua_rawset(L, -3);
}

static int l_temp_dir(lua_State *L)
{
    int owned = push_owner(L, 1);
    const char *base = as_lua_temp_base();
    size_t n = strlen(base) + sizeof "/" PREFIX "XXXXXX";
    char *buf = lua_newuserdatauv(L, n, 0);
    snprintf(buf, n, "%s/" PREFIX "XXXXXX", base);
    if (!mkdtemp(buf)) return luaL_error(L, "cannot make a temporary folder in '%s': %s", base, strerror(errno));
    /* (a record that cannot be written leaves a folder no one removes, as before) */
    char rec[512];
    int len = owner_record(rec, sizeof rec);
    lua_pushfstring(L, "%s/" OWNER, buf);
    int fd = open(lua_tostring(L, -1), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd >= 0) {
        ssize_t w = write(fd, rec, (size_t)len);
        (void)w;
        close(fd);
    }
    lua_pop(L, 1);
    remember(buf, 0);
    lua_pushstring(L, buf);
    if (owned) {
        lua_replace(L, -2); /* (the buffer) */
        set_owned(L);
    }
    return 1;
}

static int l_temp_file(lua_State *L)
{
    size_t ns;
    const char *suffix = as_lua_opt_arg_string(L, 1, "the suffix", "", &ns);
    if (ns > 32 || strchr(suffix, '/')) return as_lua_arg_error(L, 1, "the suffix", "must be at most 32 bytes, without '/'");
    int owned = push_owner(L, 2);
    int e = as_lua_push_temp_file(L, "activeshell-", suffix);
    if (e) return luaL_error(L, "cannot make a temporary file in '%s': %s", as_lua_temp_base(), strerror(e));
    if (owned) {
        remember(lua_tostring(L, -1), 1); /* (an os.exit runs no __gc: the file stayed) */
        set_owned(L);
    }
    return 1;
}

static int l_temp_file_forget(lua_State *L)
{
    const char *path = as_lua_check_path(L, 1, "temp_file_forget");
    for (made_entry **m = &made; *m; m = &(*m)->next)
        if ((*m)->is_file && !strcmp((*m)->path, path)) { /* (freed: a program that makes thousands keeps no list of them) */
            made_entry *gone = *m;
            *m = gone->next;
            free(gone);
            break;
        }
    return 0;
}

static int l_temp_dir_keep(lua_State *L)
{
    const char *path = as_lua_check_path(L, 1, "temp_dir_keep");
    lua_pushfstring(L, "%s/" OWNER, path);
    unlink(lua_tostring(L, -1));
    return 0;
}

/* Is the owner that folder dir's record names gone? (0 when unsure) */
static int owner_gone(const char *dir)
{
    char path[4096 + sizeof OWNER], rec[512];
    snprintf(path, sizeof path, "%s/" OWNER, dir);
    if (!read_small(path, rec, sizeof rec)) return 0;
    long pid;
    unsigned long long start;
    place p, r;
    if (sscanf(rec, "pid=%ld start=%llu boot=%63s host=%255s ns=%63s", &pid, &start, r.boot, r.host, r.ns) != 5 ||
        pid <= 0)
        return 0;
    here(&p);
    /* another host's or another namespace's ids are not ours to judge */
    if (strcmp(p.host, r.host) || !strcmp(p.host, "unknown") || strcmp(p.ns, r.ns) || !strcmp(p.ns, "unknown"))
        return 0;
    if (strcmp(p.boot, "unknown") && strcmp(r.boot, "unknown") && strcmp(p.boot, r.boot)) return 1; /* rebooted */
    if (kill((pid_t)pid, 0) != 0 && errno == ESRCH) return 1;
    unsigned long long now = start_time(pid);
    return start && now && now != start; /* the id taken by another process since */
}

static int l_stale_temp_dirs(lua_State *L)
{
    const char *base = as_lua_temp_base();
    lua_newtable(L);
    DIR *d = opendir(base);
    if (!d) return 1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        /* activeshell. and mkdtemp's six characters, nothing else */
        if (strncmp(e->d_name, PREFIX, sizeof PREFIX - 1) || strlen(e->d_name) != sizeof PREFIX - 1 + 6) continue;
        char dir[4096];
        snprintf(dir, sizeof dir, "%s/%s", base, e->d_name);
        struct stat st;
        if (lstat(dir, &st) != 0 || !S_ISDIR(st.st_mode) || st.st_uid != geteuid()) continue;
        if (!owner_gone(dir)) continue;
        lua_pushstring(L, dir);
        lua_rawseti(L, -2, ++n);
    }
    closedir(d);
    return 1;
}

void as_lua_register_temp_dirs(lua_State *L, int mod)
{
    static const luaL_Reg fns[] = {{"temp_dir", l_temp_dir},
                                   {"temp_dir_keep", l_temp_dir_keep},
                                   {"temp_file", l_temp_file},
                                   {"temp_file_forget", l_temp_file_forget},
                                   {"stale_temp_dirs", l_stale_temp_dirs},
                                   {NULL, NULL}};
    for (const luaL_Reg *r = fns; r->name; r++) {
        lua_pushcfunction(L, r->func);
        lua_setfield(L, mod, r->name);
    }
}
