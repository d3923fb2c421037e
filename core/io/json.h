/*
 * core/io/json.h - a tiny streaming JSON writer (escaping, nesting, commas,
 * two-space indentation) and an atomic file writer.
 *
 * Usage:
 *     lcem_json j;
 *     lcem_json_init(&j, f);
 *     lcem_json_begin_object(&j, NULL);
 *     lcem_json_string(&j, "lcem_version", LCEM_VERSION_STRING);
 *     lcem_json_begin_array(&j, "solves"); ... lcem_json_end_array(&j);
 *     lcem_json_end_object(&j);
 *     rc = lcem_json_finish(&j, err);
 * `key` is the member name inside an object and must be NULL inside an
 * array or at the top level.  Numbers are written with 17 significant
 * digits (round-trip exact); non-finite numbers are written as null (JSON
 * has no Inf/NaN).  Strings are UTF-8 passed through, with ", \ and control
 * characters escaped.  Misuse (a key inside an array, unbalanced nesting,
 * nesting deeper than LCEM_JSON_MAX_DEPTH) is remembered and reported by
 * lcem_json_finish, never a crash.
 */
#ifndef LCEM_JSON_H
#define LCEM_JSON_H

#include "lcem/common.h"

#include <stdio.h>

#define LCEM_JSON_MAX_DEPTH 32

typedef struct lcem_json {
    FILE *f;                           /* borrowed */
    int depth;
    int count[LCEM_JSON_MAX_DEPTH];    /* members written at each level */
    char kind[LCEM_JSON_MAX_DEPTH];    /* '{' or '[' */
    int misuse;                        /* first misuse seen, 0 if none */
    int top_done;
} lcem_json;

void lcem_json_init(lcem_json *j, FILE *f);
void lcem_json_begin_object(lcem_json *j, const char *key);
void lcem_json_end_object(lcem_json *j);
void lcem_json_begin_array(lcem_json *j, const char *key);
void lcem_json_end_array(lcem_json *j);
void lcem_json_string(lcem_json *j, const char *key, const char *s); /* s NULL -> null */
void lcem_json_number(lcem_json *j, const char *key, double v);
void lcem_json_int(lcem_json *j, const char *key, long long v);
void lcem_json_bool(lcem_json *j, const char *key, int v);
void lcem_json_null(lcem_json *j, const char *key);

/* Finish: checks balance, misuse and the stream's error flag; writes the
 * final newline.  Returns 0, LCEM_ERR_INTERNAL (misuse) or LCEM_ERR_IO. */
int lcem_json_finish(lcem_json *j, lcem_error *err);

/* Write a file atomically: `fill` writes the document into a temporary file
 * in the same directory as `path`, which is flushed, fsynced and renamed
 * over `path`.  On any failure the temporary is removed and `path` is left
 * as it was (never a partial file).  fill returns 0 or a negative error. */
typedef int (*lcem_json_fill_fn)(lcem_json *j, void *ud, lcem_error *err);
int lcem_json_write_atomic(const char *path, lcem_json_fill_fn fill, void *ud, lcem_error *err);

/* Check early that `path` can be created (its directory exists and is
 * writable) by creating and removing a temporary file next to it. */
int lcem_json_check_writable(const char *path, lcem_error *err);

#endif
