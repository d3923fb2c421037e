/*
 * core/util/lcem_levenshtein.h - edit distance for "did you mean ...?"
 * suggestions (private, header-only).  Shared by the plugin registry
 * (unknown term or backend names) and the parameter validator (unknown
 * keys).
 */
#ifndef LCEM_UTIL_LEVENSHTEIN_H
#define LCEM_UTIL_LEVENSHTEIN_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

/* The longest string (in bytes) whose distance is computed; longer names
 * are never suggested, and the one-row table stays on the stack. */
#define LCEM_LEVENSHTEIN_MAX 63

/* The Levenshtein distance of a and b: the least number of single-byte
 * insertions, deletions and substitutions turning a into b (bytes, so a
 * multi-byte UTF-8 character counts per byte).  SIZE_MAX if either string
 * is longer than LCEM_LEVENSHTEIN_MAX bytes. */
static inline size_t lcem_levenshtein(const char *a, const char *b)
{
    size_t la = strlen(a), lb = strlen(b);
    if (la > LCEM_LEVENSHTEIN_MAX || lb > LCEM_LEVENSHTEIN_MAX) return SIZE_MAX;
    size_t row[LCEM_LEVENSHTEIN_MAX + 1]; /* row[j]: distance of a[0..i) to b[0..j) */
    for (size_t j = 0; j <= lb; j++) row[j] = j;
    for (size_t i = 1; i <= la; i++) {
        size_t diag = row[0];
        row[0] = i;
        for (size_t j = 1; j <= lb; j++) {
            size_t up = row[j];
            size_t best = diag + (a[i - 1] != b[j - 1]);
            if (up + 1 < best) best = up + 1;
            if (row[j - 1] + 1 < best) best = row[j - 1] + 1;
            row[j] = best;
            diag = up;
        }
    }
    return row[lb];
}

#endif
