/*
 * core/plugin/plugin_loader.c - dlopen, descriptor checks, and the search-path
 * registry.  See plugin_loader.h for the contract.
 */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include "plugin/plugin_loader.h"

#include "util/lcem_levenshtein.h"

#include <dirent.h>
#include <dlfcn.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#ifndef PATH_MAX
#define PATH_MAX 4096
#endif

/* ---- loading one file --------------------------------------------------- */

const char *lcem_plugin_kind_noun(lcem_plugin_kind kind)
{
    return kind == LCEM_PLUGIN_ENERGY ? "energy term" : kind == LCEM_PLUGIN_SOLVER ? "backend" : "plugin";
}

static const char *kind_word(uint32_t kind)
{
    return kind == LCEM_PLUGIN_ENERGY ? "energy" : kind == LCEM_PLUGIN_SOLVER ? "solver" : "unknown-kind";
}

static int valid_name(const char *s)
{
    if (!s || !*s) return 0;
    for (const char *p = s; *p; p++) {
        char c = *p;
        if (!(c == '_' || c == '-' || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9')))
            return 0;
    }
    return 1;
}

/* The smallest descriptors this host can use: everything up to the last
 * required op.  Later fields are optional and read as zero when absent. */
#define ENERGY_OPS_MIN (offsetof(lcem_energy_ops, eval) + sizeof(void *))
#define SOLVER_OPS_MIN (offsetof(lcem_solver_ops, minimize) + sizeof(void *))

/* The required ops and the declared fields of an energy descriptor. */
static int check_energy_ops(const lcem_energy_ops *o, const char *path, lcem_error *err)
{
    const char *missing = !o->create ? "create" : !o->destroy ? "destroy" : !o->eval ? "eval" : NULL;
    if (missing) return lcem_error_set(err, LCEM_ERR_PLUGIN, "plugin %s: required op '%s' is NULL", path, missing);
    if (o->n_fields > 0 && (!o->fields || !o->eval_fields))
        return lcem_error_set(err, LCEM_ERR_PLUGIN, "plugin %s: declares %zu output fields but %s is NULL", path,
                              o->n_fields, !o->fields ? "fields" : "eval_fields");
    if (o->inputs & ~(unsigned)(LCEM_IN_DIFF_MASK | LCEM_IN_EIG))
        return lcem_error_set(err, LCEM_ERR_PLUGIN, "plugin %s: unknown input bits 0x%x (energy ABI %u)", path,
                              o->inputs & ~(unsigned)(LCEM_IN_DIFF_MASK | LCEM_IN_EIG), LCEM_ENERGY_ABI_VERSION);
    for (size_t k = 0; k < o->n_fields; k++)
        if (!lcem_ident_valid(o->fields[k].name) || o->fields[k].ncomp < 1 || o->fields[k].ncomp > 9)
            return lcem_error_set(err, LCEM_ERR_PLUGIN, "plugin %s: output field %zu ('%s', %d components) is invalid",
                                  path, k, o->fields[k].name ? o->fields[k].name : "(null)", o->fields[k].ncomp);
    return 0;
}

static int check_solver_ops(const lcem_solver_ops *o, const char *path, lcem_error *err)
{
    const char *missing = !o->create ? "create" : !o->destroy ? "destroy" : !o->minimize ? "minimize" : NULL;
    if (missing) return lcem_error_set(err, LCEM_ERR_PLUGIN, "plugin %s: required op '%s' is NULL", path, missing);
    return 0;
}

int lcem_plugin_open(const char *path, lcem_plugin_kind kind, lcem_plugin_handle *h, lcem_error *err)
{
    memset(h, 0, sizeof *h);
    const uint32_t want_abi = kind == LCEM_PLUGIN_ENERGY ? LCEM_ENERGY_ABI_VERSION : LCEM_SOLVER_ABI_VERSION;

    dlerror();
    void *dl = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!dl) {
        const char *e = dlerror();
        return lcem_error_set(err, LCEM_ERR_PLUGIN, "plugin %s: cannot load (lcem %s, plugin ABI %u): %s", path,
                              LCEM_VERSION_STRING, LCEM_PLUGIN_ABI_VERSION, e ? e : "unknown dlopen error");
    }
    /* From here on the handle stays open forever (never dlclose: the
     * plugin may have registered destructors, and its strings may be in
     * use by error messages). */
    dlerror();
    void *sym = dlsym(dl, LCEM_PLUGIN_ENTRY_SYMBOL);
    if (!sym) {
        return lcem_error_set(err, LCEM_ERR_PLUGIN,
                              "plugin %s: no entry symbol '%s' (not an lcem plugin, or built without "
                              "LCEM_PLUGIN_DEFINE); this lcem %s speaks plugin ABI %u",
                              path, LCEM_PLUGIN_ENTRY_SYMBOL, LCEM_VERSION_STRING, LCEM_PLUGIN_ABI_VERSION);
    }
    lcem_plugin_entry_fn entry;
    memcpy(&entry, &sym, sizeof entry); /* object -> function pointer, as POSIX allows */
    const lcem_plugin_info *info = entry();
    if (!info)
        return lcem_error_set(err, LCEM_ERR_PLUGIN, "plugin %s: %s() returned NULL", path,
                              LCEM_PLUGIN_ENTRY_SYMBOL);
    if (info->abi_version != LCEM_PLUGIN_ABI_VERSION)
        return lcem_error_set(err, LCEM_ERR_PLUGIN, "plugin %s: plugin-entry ABI %u, this lcem speaks %u", path,
                              info->abi_version, LCEM_PLUGIN_ABI_VERSION);
    if (info->struct_size < sizeof(lcem_plugin_info))
        return lcem_error_set(err, LCEM_ERR_PLUGIN,
                              "plugin %s: lcem_plugin_info of %u bytes, this lcem (plugin ABI %u) needs %zu", path,
                              info->struct_size, LCEM_PLUGIN_ABI_VERSION, sizeof(lcem_plugin_info));
    if (info->kind != (uint32_t)kind)
        return lcem_error_set(err, LCEM_ERR_PLUGIN, "plugin %s: is a%s %s plugin (kind %u), expected a%s %s plugin (kind %u)",
                              path, info->kind == LCEM_PLUGIN_ENERGY ? "n" : "", kind_word(info->kind), info->kind,
                              kind == LCEM_PLUGIN_ENERGY ? "n" : "", kind_word(kind), (unsigned)kind);
    if (info->kind_abi != want_abi)
        return lcem_error_set(err, LCEM_ERR_PLUGIN, "plugin %s: %s ABI %u, this lcem speaks %u", path,
                              kind_word(kind), info->kind_abi, want_abi);
    if (!info->ops)
        return lcem_error_set(err, LCEM_ERR_PLUGIN, "plugin %s: descriptor has no ops (%s ABI %u)", path,
                              kind_word(kind), want_abi);

    /* The first two fields are common to both ops structs. */
    const uint32_t *head = info->ops;
    if (head[0] != want_abi)
        return lcem_error_set(err, LCEM_ERR_PLUGIN, "plugin %s: %s ops ABI %u, this lcem speaks %u", path,
                              kind_word(kind), head[0], want_abi);
    size_t need = kind == LCEM_PLUGIN_ENERGY ? ENERGY_OPS_MIN : SOLVER_OPS_MIN;
    size_t full = kind == LCEM_PLUGIN_ENERGY ? sizeof(lcem_energy_ops) : sizeof(lcem_solver_ops);
    if (head[1] < need)
        return lcem_error_set(err, LCEM_ERR_PLUGIN,
                              "plugin %s: %s ops of %u bytes, this lcem (%s ABI %u) needs at least %zu", path,
                              kind_word(kind), head[1], kind_word(kind), want_abi, need);
    size_t ncopy = head[1] < full ? head[1] : full;
    void *dst = kind == LCEM_PLUGIN_ENERGY ? (void *)&h->energy : (void *)&h->solver;
    memcpy(dst, info->ops, ncopy); /* the rest stays zero: optional ops absent */

    char owner[PATH_MAX + 64];
    const char *name = kind == LCEM_PLUGIN_ENERGY ? h->energy.name : h->solver.name;
    const lcem_param_spec *params = kind == LCEM_PLUGIN_ENERGY ? h->energy.params : h->solver.params;
    size_t n_params = kind == LCEM_PLUGIN_ENERGY ? h->energy.n_params : h->solver.n_params;
    int rc = kind == LCEM_PLUGIN_ENERGY ? check_energy_ops(&h->energy, path, err) : check_solver_ops(&h->solver, path, err);
    if (rc) return rc;
    if (!valid_name(name))
        return lcem_error_set(err, LCEM_ERR_PLUGIN, "plugin %s: invalid name '%s' (want non-empty [A-Za-z0-9_-]*)",
                              path, name ? name : "(null)");
    snprintf(owner, sizeof owner, "plugin %s (%s '%s')", path, kind_word(kind), name);
    rc = lcem_schema_check(params, n_params, owner, err);
    if (rc) return rc;

    h->kind = kind;
    h->name = name;
    h->info = info;
    return 0;
}

/* ---- registry ----------------------------------------------------------- */

typedef struct reg_item {
    lcem_registry_item pub;
    lcem_plugin_handle handle;
    char *path, *stem, *error;
} reg_item;

struct lcem_registry {
    char **dirs;
    size_t ndirs;
    reg_item **items; /* pointers so that handles never move */
    size_t nitems, cap;
    int scanned;
};

static char *xstrdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *p = malloc(n);
    if (p) memcpy(p, s, n);
    return p;
}

/* Append dir unless a directory with the same real path is already in. */
static int add_dir(lcem_registry *r, const char *dir)
{
    if (!dir || !*dir) return 0;
    char real[PATH_MAX];
    const char *key = realpath(dir, real) ? real : dir;
    for (size_t k = 0; k < r->ndirs; k++) {
        char other[PATH_MAX];
        const char *ok = realpath(r->dirs[k], other) ? other : r->dirs[k];
        if (strcmp(ok, key) == 0) return 0;
    }
    char **d = realloc(r->dirs, (r->ndirs + 1) * sizeof *d);
    if (!d) return -1;
    r->dirs = d;
    if (!(r->dirs[r->ndirs] = xstrdup(dir))) return -1;
    r->ndirs++;
    return 0;
}

static int add_path_list(lcem_registry *r, const char *list)
{
    if (!list) return 0;
    const char *p = list;
    while (*p) {
        size_t len = strcspn(p, ":");
        if (len > 0 && len < PATH_MAX) {
            char buf[PATH_MAX];
            memcpy(buf, p, len);
            buf[len] = '\0';
            if (add_dir(r, buf)) return -1;
        }
        p += len;
        if (*p == ':') p++;
    }
    return 0;
}

/* Is the running executable inside `root`?  Compares real paths. */
#ifdef LCEM_BUILD_ROOT
static int running_from(const char *root)
{
    char exe[PATH_MAX], rroot[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0) return 0;
    exe[n] = '\0';
    if (!realpath(root, rroot)) return 0;
    size_t len = strlen(rroot);
    return strncmp(exe, rroot, len) == 0 && (exe[len] == '/' || len == 1);
}
#endif

int lcem_running_in_build_tree(void)
{
#ifdef LCEM_BUILD_ROOT
    return running_from(LCEM_BUILD_ROOT);
#else
    return 0;
#endif
}

int lcem_registry_create(lcem_registry **out, const lcem_registry_opts *opts, lcem_error *err)
{
    static const lcem_registry_opts defaults = LCEM_REGISTRY_OPTS_DEFAULT;
    if (!opts) opts = &defaults;
    *out = NULL;
    lcem_registry *r = calloc(1, sizeof *r);
    if (!r) return lcem_error_set(err, LCEM_ERR_NOMEM, "registry: out of memory");
    int bad = 0;
    if (opts->plugin_path)
        bad |= add_path_list(r, opts->plugin_path);
    else if (opts->use_env)
        bad |= add_path_list(r, getenv("LCEM_PLUGIN_PATH"));
    if (opts->use_builtin) {
#ifdef LCEM_BUILD_PLUGIN_DIR
        if (lcem_running_in_build_tree()) bad |= add_dir(r, LCEM_BUILD_PLUGIN_DIR);
#endif
#ifdef LCEM_INSTALL_PLUGIN_DIR
        bad |= add_dir(r, LCEM_INSTALL_PLUGIN_DIR);
#endif
    }
    if (bad) {
        lcem_registry_destroy(&r);
        return lcem_error_set(err, LCEM_ERR_NOMEM, "registry: out of memory");
    }
    *out = r;
    return 0;
}

void lcem_registry_destroy(lcem_registry **pr)
{
    if (!pr || !*pr) return;
    lcem_registry *r = *pr;
    for (size_t k = 0; k < r->ndirs; k++) free(r->dirs[k]);
    free(r->dirs);
    for (size_t k = 0; k < r->nitems; k++) {
        free(r->items[k]->path);
        free(r->items[k]->stem);
        free(r->items[k]->error);
        free(r->items[k]);
    }
    free(r->items);
    free(r);
    *pr = NULL;
}

size_t lcem_registry_dir_count(const lcem_registry *r) { return r->ndirs; }
const char *lcem_registry_dir(const lcem_registry *r, size_t k) { return k < r->ndirs ? r->dirs[k] : NULL; }

static int cmp_str(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

/* Candidate file?  Sets kind and the stem's [start, len). */
static int candidate(const char *fname, lcem_plugin_kind *kind, size_t *start, size_t *len)
{
    static const char *const prefix[2] = {"lcem_energy_", "lcem_solver_"};
    size_t n = strlen(fname);
    if (n < 4 || strcmp(fname + n - 3, ".so") != 0) return 0;
    for (int k = 0; k < 2; k++) {
        size_t pl = strlen(prefix[k]);
        if (n > pl + 3 && strncmp(fname, prefix[k], pl) == 0) {
            *kind = k == 0 ? LCEM_PLUGIN_ENERGY : LCEM_PLUGIN_SOLVER;
            *start = pl;
            *len = n - pl - 3;
            return 1;
        }
    }
    return 0;
}

static int scan_dir(lcem_registry *r, int level)
{
    DIR *d = opendir(r->dirs[level]);
    if (!d) return 0;
    char **names = NULL;
    size_t nn = 0, cap = 0;
    int rc = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        lcem_plugin_kind kind;
        size_t st, len;
        if (!candidate(e->d_name, &kind, &st, &len)) continue;
        if (nn == cap) {
            cap = cap ? 2 * cap : 16;
            char **p = realloc(names, cap * sizeof *p);
            if (!p) { rc = -1; break; }
            names = p;
        }
        if (!(names[nn] = xstrdup(e->d_name))) { rc = -1; break; }
        nn++;
    }
    closedir(d);
    if (rc == 0 && nn > 1) qsort(names, nn, sizeof *names, cmp_str);
    for (size_t k = 0; rc == 0 && k < nn; k++) {
        lcem_plugin_kind kind;
        size_t st, len;
        candidate(names[k], &kind, &st, &len);
        reg_item *it = calloc(1, sizeof *it);
        size_t plen = strlen(r->dirs[level]) + strlen(names[k]) + 2;
        if (!it || !(it->path = malloc(plen)) || !(it->stem = malloc(len + 1))) {
            if (it) free(it->path);
            free(it);
            rc = -1;
            break;
        }
        snprintf(it->path, plen, "%s/%s", r->dirs[level], names[k]);
        memcpy(it->stem, names[k] + st, len);
        it->stem[len] = '\0';
        if (r->nitems == r->cap) {
            size_t c = r->cap ? 2 * r->cap : 32;
            reg_item **p = realloc(r->items, c * sizeof *p);
            if (!p) {
                free(it->path);
                free(it->stem);
                free(it);
                rc = -1;
                break;
            }
            r->items = p;
            r->cap = c;
        }
        r->items[r->nitems++] = it;

        lcem_error e2;
        lcem_error_clear(&e2);
        it->pub.kind = kind;
        it->pub.path = it->path;
        it->pub.stem = it->stem;
        it->pub.level = level;
        if (lcem_plugin_open(it->path, kind, &it->handle, &e2) == 0) {
            it->pub.ok = 1;
            it->pub.plugin = &it->handle;
        } else {
            it->error = xstrdup(e2.msg);
            it->pub.error = it->error ? it->error : "load failed";
        }
    }
    for (size_t k = 0; k < nn; k++) free(names[k]);
    free(names);
    return rc;
}

int lcem_registry_scan(lcem_registry *r, lcem_error *err)
{
    if (r->scanned) return 0;
    for (size_t k = 0; k < r->ndirs; k++)
        if (scan_dir(r, (int)k)) return lcem_error_set(err, LCEM_ERR_NOMEM, "registry: out of memory while scanning");
    /* Mark shadowed plugins: a name already provided by an earlier level. */
    for (size_t k = 0; k < r->nitems; k++) {
        reg_item *a = r->items[k];
        if (!a->pub.ok) continue;
        for (size_t j = 0; j < k; j++) {
            reg_item *b = r->items[j];
            if (b->pub.ok && b->pub.kind == a->pub.kind && b->pub.level < a->pub.level &&
                strcmp(b->handle.name, a->handle.name) == 0) {
                a->pub.shadowed = 1;
                break;
            }
        }
    }
    r->scanned = 1;
    return 0;
}

size_t lcem_registry_count(lcem_registry *r)
{
    lcem_registry_scan(r, NULL);
    return r->nitems;
}

const lcem_registry_item *lcem_registry_item_at(lcem_registry *r, size_t k)
{
    lcem_registry_scan(r, NULL);
    return k < r->nitems ? &r->items[k]->pub : NULL;
}

/* Append to a bounded buffer. */
static void cat(char *buf, size_t size, const char *fmt, const char *s)
{
    size_t used = strlen(buf);
    if (used + 1 < size) snprintf(buf + used, size - used, fmt, s);
}

int lcem_registry_find(lcem_registry *r, lcem_plugin_kind kind, const char *name,
                       const lcem_plugin_handle **out, lcem_error *err)
{
    *out = NULL;
    int rc = lcem_registry_scan(r, err);
    if (rc) return rc;
    const char *noun = lcem_plugin_kind_noun(kind);
    for (size_t level = 0; level < r->ndirs; level++) {
        const reg_item *found = NULL, *broken = NULL;
        for (size_t k = 0; k < r->nitems; k++) {
            const reg_item *it = r->items[k];
            if (it->pub.level != (int)level || it->pub.kind != kind) continue;
            if (it->pub.ok && strcmp(it->handle.name, name) == 0) {
                if (found)
                    return lcem_error_set(err, LCEM_ERR_PLUGIN,
                                          "%s '%s' is declared by two files of the same directory: %s and %s "
                                          "(remove one)",
                                          noun, name, found->path, it->path);
                found = it;
            } else if (!it->pub.ok && strcmp(it->stem, name) == 0) {
                broken = it;
            }
        }
        if (found) {
            *out = &found->handle;
            return 0;
        }
        if (broken) return lcem_error_set(err, LCEM_ERR_PLUGIN, "%s", broken->error);
    }

    /* Not found: say where we looked and what exists. */
    char searched[512] = "", known[512] = "", best[64] = "";
    size_t best_d = (size_t)-1;
    for (size_t k = 0; k < r->ndirs; k++) cat(searched, sizeof searched, k ? ", %s" : "%s", r->dirs[k]);
    if (r->ndirs == 0) snprintf(searched, sizeof searched, "no directories; set LCEM_PLUGIN_PATH");
    int nk = 0;
    for (size_t k = 0; k < r->nitems; k++) {
        const reg_item *it = r->items[k];
        if (!it->pub.ok || it->pub.kind != kind || it->pub.shadowed) continue;
        int dup = 0;
        for (size_t j = 0; j < k; j++)
            if (r->items[j]->pub.ok && r->items[j]->pub.kind == kind && strcmp(r->items[j]->handle.name, it->handle.name) == 0)
                dup = 1;
        if (dup) continue;
        cat(known, sizeof known, nk++ ? ", %s" : "%s", it->handle.name);
        size_t d = lcem_levenshtein(name, it->handle.name);
        if (d < best_d) {
            best_d = d;
            snprintf(best, sizeof best, "%s", it->handle.name);
        }
    }
    char hint[128] = "";
    if (best[0] && best_d <= 2 && best_d < strlen(name)) snprintf(hint, sizeof hint, "; did you mean '%s'?", best);
    return lcem_error_set(err, LCEM_ERR_PLUGIN, "no %s '%s' (searched: %s); known: %s%s", noun, name, searched,
                          nk ? known : "none", hint);
}

int lcem_registry_energy(lcem_registry *r, const char *name, const lcem_energy_ops **ops, lcem_error *err)
{
    const lcem_plugin_handle *h;
    int rc = lcem_registry_find(r, LCEM_PLUGIN_ENERGY, name, &h, err);
    *ops = rc ? NULL : &h->energy;
    return rc;
}

int lcem_registry_solver(lcem_registry *r, const char *name, const lcem_solver_ops **ops, lcem_error *err)
{
    const lcem_plugin_handle *h;
    int rc = lcem_registry_find(r, LCEM_PLUGIN_SOLVER, name, &h, err);
    *ops = rc ? NULL : &h->solver;
    return rc;
}
