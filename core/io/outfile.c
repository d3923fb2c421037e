/*
 * core/io/outfile.c - atomic output files and the path rules of outfile.h.
 */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include "io/outfile.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

static const char *kind_of(mode_t m)
{
    if (S_ISDIR(m)) return "a directory";
    if (S_ISCHR(m)) return "a character device";
    if (S_ISBLK(m)) return "a block device";
    if (S_ISFIFO(m)) return "a FIFO";
    if (S_ISSOCK(m)) return "a socket";
    return "not a regular file";
}

int lcem_mkdirs(const char *dir, const char *what, lcem_error *err)
{
    char buf[4096];
    size_t n = strlen(dir);
    if (n == 0) return LCEM_OK;
    if (n >= sizeof buf)
        return lcem_error_set(err, LCEM_ERR_IO, "cannot write %s: directory '%.200s...' too long", what, dir);
    memcpy(buf, dir, n + 1);
    /* Walk the components left to right; each prefix must be, or become, a
     * directory.  mkdir's EEXIST is then checked with stat, which follows
     * symlinks to directories as a user expects. */
    for (size_t i = 1; i <= n; i++) {
        if (buf[i] != '/' && buf[i] != '\0') continue;
        if (buf[i - 1] == '/') continue; /* "a//b" */
        char c = buf[i];
        buf[i] = '\0';
        if (mkdir(buf, 0777) != 0) {
            int e = errno;
            struct stat st;
            if (stat(buf, &st) != 0)
                return lcem_error_set(err, LCEM_ERR_IO, "cannot write %s: cannot create directory '%s': %s", what,
                                      buf, strerror(e));
            if (!S_ISDIR(st.st_mode))
                return lcem_error_set(err, LCEM_ERR_IO, "cannot write %s: '%s' exists and is %s, not a directory",
                                      what, buf, kind_of(st.st_mode));
        }
        buf[i] = c;
    }
    return LCEM_OK;
}

/* The pid of a temporary ".<name>.tmp.<pid>.XXXXXX" (mkstemp's six
 * characters), or 0 if fname is not one. */
static long temp_pid(const char *fname)
{
    if (fname[0] != '.') return 0;
    const char *t = NULL;
    for (const char *q = strstr(fname, ".tmp."); q; q = strstr(q + 1, ".tmp.")) t = q;
    if (!t || t == fname) return 0;
    char *end = NULL;
    long pid = strtol(t + 5, &end, 10);
    if (pid <= 0 || end == t + 5 || *end != '.' || strlen(end + 1) != 6) return 0;
    for (const char *c = end + 1; *c; c++)
        if (!((*c >= 'a' && *c <= 'z') || (*c >= 'A' && *c <= 'Z') || (*c >= '0' && *c <= '9'))) return 0;
    return pid;
}

/* Remove the temporaries in dir (every target's, not only this one's) of
 * processes that no longer exist: a SIGKILLed run leaves them, and the next
 * run into the same directory clears them whatever it writes. */
static void remove_stale(const char *dir)
{
    DIR *d = opendir(*dir ? dir : ".");
    if (!d) return;
    struct dirent *de;
    while ((de = readdir(d)) != NULL) {
        long pid = temp_pid(de->d_name);
        if (pid <= 0 || pid == (long)getpid()) continue;
        if (kill((pid_t)pid, 0) == 0 || errno != ESRCH) continue; /* alive, or not ours to judge */
        char full[4096 + 256];
        snprintf(full, sizeof full, "%s%s", dir, de->d_name);
        unlink(full);
    }
    closedir(d);
}

void lcem_outfile_clean_dir(const char *path)
{
    const char *slash = strrchr(path, '/');
    char dir[4096];
    snprintf(dir, sizeof dir, "%.*s", slash ? (int)(slash - path) + 1 : 0, path);
    remove_stale(dir);
}

/* The path rules of outfile.h: parents created, an existing target a
 * regular file (a symlink resolved: o->path is what commit replaces). */
static int resolve_target(lcem_outfile *o, const char *path, const char *what, lcem_error *err)
{
    memset(o, 0, sizeof *o);
    o->what = what;
    if (!path || !*path) return lcem_error_set(err, LCEM_ERR_INVALID, "cannot write %s: empty file name", what);
    int n0 = snprintf(o->shown, sizeof o->shown, "%s", path);
    if (n0 < 0 || (size_t)n0 >= sizeof o->shown)
        return lcem_error_set(err, LCEM_ERR_IO, "cannot write %s '%.200s...': path too long", what, path);
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    if (!*base || !strcmp(base, ".") || !strcmp(base, ".."))
        return lcem_error_set(err, LCEM_ERR_IO, "cannot write %s '%s': not a file name", what, path);
    if (slash && slash > path) {
        char dir[4096];
        snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
        int rc = lcem_mkdirs(dir, what, err);
        if (rc) return rc;
    }
    const char *target = path;
    char resolved[PATH_MAX];
    struct stat st;
    if (lstat(path, &st) == 0) {
        if (S_ISLNK(st.st_mode)) {
            if (!realpath(path, resolved))
                return lcem_error_set(err, LCEM_ERR_IO, "cannot write %s '%s': a symbolic link that does not resolve (%s)",
                                      what, path, strerror(errno));
            if (stat(resolved, &st) != 0)
                return lcem_error_set(err, LCEM_ERR_IO, "cannot write %s '%s': %s", what, path, strerror(errno));
            target = resolved;
        }
        if (!S_ISREG(st.st_mode))
            return lcem_error_set(err, LCEM_ERR_IO,
                                  "cannot write %s '%s': it is %s; lcem writes only regular files (never replaces "
                                  "anything else)",
                                  what, path, kind_of(st.st_mode));
    } else if (errno != ENOENT) {
        return lcem_error_set(err, LCEM_ERR_IO, "cannot write %s '%s': %s", what, path, strerror(errno));
    }
    int n1 = snprintf(o->path, sizeof o->path, "%s", target);
    if (n1 < 0 || (size_t)n1 >= sizeof o->path)
        return lcem_error_set(err, LCEM_ERR_IO, "cannot write %s '%.200s...': path too long", what, path);
    lcem_outfile_clean_dir(o->path);
    return LCEM_OK;
}

/* The mode an ordinary fopen would give a new file. */
static void fopen_mode(int fd)
{
    mode_t mask = umask(0);
    umask(mask);
    (void)fchmod(fd, 0666 & ~mask);
}

int lcem_outfile_open(lcem_outfile *o, const char *path, const char *what, lcem_error *err)
{
    int rc = resolve_target(o, path, what, err);
    if (rc) return rc;
    const char *tslash = strrchr(o->path, '/');
    const char *tbase = tslash ? tslash + 1 : o->path;
    size_t dlen = tslash ? (size_t)(tslash - o->path) + 1 : 0;
    int n2 = snprintf(o->tmp, sizeof o->tmp, "%.*s.%s.tmp.%ld.XXXXXX", (int)dlen, o->path, tbase, (long)getpid());
    if (n2 < 0 || (size_t)n2 >= sizeof o->tmp)
        return lcem_error_set(err, LCEM_ERR_IO, "cannot write %s '%.200s...': path too long", what, path);
    int fd = mkstemp(o->tmp);
    if (fd < 0) return lcem_error_set(err, LCEM_ERR_IO, "cannot write %s '%s': %s", what, path, strerror(errno));
    fopen_mode(fd); /* mkstemp creates 0600 */
    o->f = fdopen(fd, "wb");
    if (!o->f) {
        int e = errno;
        close(fd);
        unlink(o->tmp);
        o->tmp[0] = '\0';
        return lcem_error_set(err, LCEM_ERR_IO, "cannot write %s '%s': %s", what, path, strerror(e));
    }
    return LCEM_OK;
}

int lcem_outfile_open_live(lcem_outfile *o, const char *path, const char *what, const char *head,
                           lcem_error *err)
{
    if (!head) {
        int rc = resolve_target(o, path, what, err);
        if (rc) return rc;
        o->live = 1;
        o->f = fopen(o->path, "wb");
        if (!o->f) return lcem_error_set(err, LCEM_ERR_IO, "cannot write %s '%s': %s", what, path, strerror(errno));
        /* one write(2) per line: a reader (or a kill) never sees half a row */
        setvbuf(o->f, NULL, _IOLBF, 1 << 16);
        return LCEM_OK;
    }
    /* the head through a temporary, renamed once it is on disk: the name
     * never shows an empty file; the stream stays open on the renamed file */
    int rc = lcem_outfile_open(o, path, what, err);
    if (rc) return rc;
    setvbuf(o->f, NULL, _IOLBF, 1 << 16);
    int e = 0;
    const char *step = "";
    if (fputs(head, o->f) == EOF || fflush(o->f) != 0) e = errno ? errno : EIO;
    if (!e && rename(o->tmp, o->path) != 0) {
        e = errno;
        step = "rename: ";
    }
    if (e) {
        lcem_outfile_abort(o);
        return lcem_error_set(err, LCEM_ERR_IO, "cannot write %s '%s': %s%s", what, path, step, strerror(e));
    }
    o->tmp[0] = '\0';
    o->live = 1;
    return LCEM_OK;
}

int lcem_outfile_release(lcem_outfile *o, lcem_error *err)
{
    if (!o->f) return LCEM_OK;
    int e = o->errnum;
    if (fclose(o->f) != 0 && !e) e = errno ? errno : EIO;
    o->f = NULL;
    o->released = 1;
    if (!e) return LCEM_OK;
    unlink(o->tmp);
    return lcem_error_set(err, LCEM_ERR_IO, "cannot write %s '%s': %s", o->what, o->shown, strerror(e));
}

int lcem_outfile_write(lcem_outfile *o, const void *data, size_t n)
{
    if (n == 0) return 0;
    if (o->errnum) return -1;
    errno = 0;
    if (fwrite(data, 1, n, o->f) != n) {
        o->errnum = errno ? errno : EIO;
        return -1;
    }
    return 0;
}

void lcem_outfile_abort(lcem_outfile *o)
{
    if (o->f) {
        fclose(o->f);
        o->f = NULL;
        unlink(o->live ? o->path : o->tmp);
    } else if (o->released) {
        unlink(o->tmp);
    }
    o->released = 0;
}

/* A file another writer filled (lcem_outfile_release): fsync it by name. */
static int sync_released(const char *tmp)
{
    int fd = open(tmp, O_RDONLY);
    if (fd < 0) return errno;
    int e = fsync(fd) != 0 ? errno : 0;
    close(fd);
    return e;
}

int lcem_outfile_commit(lcem_outfile *o, lcem_error *err)
{
    const char *step = "";
    int e = o->errnum;
    if (o->f) {
        if (!e && (fflush(o->f) != 0 || ferror(o->f))) e = errno ? errno : EIO;
        if (!e && fsync(fileno(o->f)) != 0) {
            e = errno;
            step = "fsync: ";
        }
        int rc = fclose(o->f);
        o->f = NULL;
        if (!e && rc != 0) e = errno ? errno : EIO;
    } else if (o->released) {
        o->released = 0;
        if (!e && (e = sync_released(o->tmp))) step = "fsync: ";
    } else {
        return lcem_error_set(err, LCEM_ERR_INTERNAL, "cannot write %s '%s': committed twice", o->what, o->shown);
    }
    if (o->live) { /* written in place: nothing to rename */
        if (e) return lcem_error_set(err, LCEM_ERR_IO, "cannot write %s '%s': %s%s", o->what, o->shown, step, strerror(e));
        return LCEM_OK;
    }
    if (!e && rename(o->tmp, o->path) != 0) {
        e = errno;
        step = "rename: ";
    }
    if (e) {
        unlink(o->tmp);
        return lcem_error_set(err, LCEM_ERR_IO, "cannot write %s '%s': %s%s", o->what, o->shown, step, strerror(e));
    }
    return LCEM_OK;
}

int lcem_outfile_check(const char *path, const char *what, lcem_error *err)
{
    lcem_outfile o;
    int rc = lcem_outfile_open(&o, path, what, err);
    if (rc) return rc;
    lcem_outfile_abort(&o);
    return LCEM_OK;
}
