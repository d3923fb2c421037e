/*
 * core/io/outfile.h - the one way lcem writes an output file: atomically
 * (a temporary next to the target, then rename), so that a reader never
 * sees a partial file and a failed or killed run leaves the previous file,
 * or none, in place.
 *
 * Rules every writer follows through this object:
 *   - Missing parent directories are created (mode 0777 & ~umask), one
 *     component at a time with mkdir(2); no shell is involved.  A
 *     component that exists and is not a directory is an error naming it.
 *   - An existing target must be a regular file.  A directory, device
 *     node, FIFO or socket is refused (so `--json /dev/null` is an error,
 *     never a replaced /dev/null).
 *   - A symbolic link is written THROUGH: the temporary is made next to the
 *     file the link resolves to and renamed over that file, so the link
 *     stays a link.  A dangling link is refused.
 *   - Temporaries are named ".<base>.tmp.<pid>.XXXXXX".  Opening a file
 *     removes every such temporary in its directory whose process no
 *     longer exists (a SIGKILLed run), so they never accumulate: the next
 *     run into the same directory clears them, whatever files it writes.
 *
 * A *live* file (lcem_outfile_open_live: the history of a running solve)
 * follows the same path rules but is written in place under its final
 * name, one line per write(2), so that it can be watched while the run goes
 * and a killed run leaves every complete line (docs/outputs.md).
 */
#ifndef LCEM_OUTFILE_H
#define LCEM_OUTFILE_H

#include <stdio.h>

#include "lcem/common.h"

/* An output file being written: f is the temporary.  `what` names the kind
 * of file in messages ("VTU file", "CSV file"); it must outlive the object
 * (a literal).  path is the file that commit replaces (the symlink's target
 * when the user's path is a symlink); shown is the user's path, for
 * messages. */
typedef struct lcem_outfile {
    FILE *f;
    const char *what;
    int errnum;        /* errno of the first failed write, 0 if none */
    int live;          /* written in place (lcem_outfile_open_live) */
    int released;      /* f closed for another writer (lcem_outfile_release) */
    char path[4096];
    char shown[4096];
    char tmp[4096];
} lcem_outfile;

/* Check the path under the rules above, create its parent directories and
 * the temporary, with the umask-governed mode an ordinary fopen would give. */
int lcem_outfile_open(lcem_outfile *o, const char *path, const char *what, lcem_error *err);
/* The same path rules, but the file is written in place and line-buffered:
 * commit flushes, fsyncs and closes it; abort closes and removes it.  With
 * head (one or more complete lines, or NULL) the file appears under its
 * name only with head in it: head goes to a temporary that is renamed over
 * the target, so a run killed at any moment never leaves a live CSV without
 * its header.  Without head the target is truncated in place. */
int lcem_outfile_open_live(lcem_outfile *o, const char *path, const char *what, const char *head,
                           lcem_error *err);
/* Close f but keep the temporary o->tmp for another writer (a child process
 * such as gnuplot writes it by name); commit then fsyncs and renames it,
 * abort removes it. */
int lcem_outfile_release(lcem_outfile *o, lcem_error *err);
/* Remove the stale temporaries (dead processes') in the directory of path. */
void lcem_outfile_clean_dir(const char *path);

/* Write n bytes; returns 0, or -1 after remembering errno (the first
 * failure is reported by commit, so writers may go on and check once). */
int lcem_outfile_write(lcem_outfile *o, const void *data, size_t n);
/* Flush, fsync, close and rename over path; on failure (including an
 * earlier failed write) removes the temporary and reports the first
 * system error. */
int lcem_outfile_commit(lcem_outfile *o, lcem_error *err);
/* Close and remove the temporary (after an error of the writer). */
void lcem_outfile_abort(lcem_outfile *o);

/* Validate an output path before a long run: the rules above, parent
 * directories created, a temporary created and removed.  Nothing is left
 * behind but the directories. */
int lcem_outfile_check(const char *path, const char *what, lcem_error *err);

/* Create the directory dir and its missing parents (like mkdir -p, without
 * a shell).  An existing directory is fine. */
int lcem_mkdirs(const char *dir, const char *what, lcem_error *err);

#endif
