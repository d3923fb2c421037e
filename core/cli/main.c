/*
 * core/cli/main.c - the `lcem` command line.
 *
 *   lcem run SCENE.lua [--set key=value ...] [--json FILE] [--quiet]
 *   lcem check SCENE.lua [--set key=value ...] [--json FILE] [--quiet]
 *   lcem plugins
 *   lcem --help | --version
 *
 * Exit codes: 0 success; 1 the scenario failed (a Lua error, a bad input,
 * a failed check); 2 a usage error; 130 interrupted by SIGINT.
 * Errors are printed as "lcem: <message>" on stderr.
 */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include "io/json.h"
#include "lua/lua_lcem.h"
#include "lua/lua_params.h"
#include "plugin/plugin_loader.h"

#include <lauxlib.h>
#include <lualib.h>
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifndef LCEM_NOT_BUILT
#define LCEM_NOT_BUILT ""
#endif

static void usage(FILE *f)
{
    fputs("usage: lcem run SCENE.lua [--set key=value ...] [--json FILE] [--quiet]\n"
          "       lcem check SCENE.lua [--set key=value ...] [--json FILE] [--quiet]\n"
          "       lcem plugins\n"
          "       lcem --help | --version\n"
          "\n"
          "  run      run a Lua scenario (see scripts/ for examples)\n"
          "  check    run it with every scene:solve replaced by a finite-difference\n"
          "           check of each term's gradient and Hessian on that scene\n"
          "  plugins  list the energy terms and backends found, with their parameters\n"
          "\n"
          "  --set key=value  override a parameter the scenario declares with\n"
          "                   lcem.parameters{...} (repeatable)\n"
          "  --json FILE      write a JSON summary of the run (written atomically)\n"
          "  --quiet          no progress output\n"
          "  --checkpoint-every S  write the running stage's configuration every S seconds\n"
          "  --checkpoint FILE     where (default lcem.checkpoint), atomically\n"
          "  --restart FILE   the stage named in FILE starts from its configuration\n"
          "\n"
          "Plugins are searched in LCEM_PLUGIN_PATH (colon-separated), then the build\n"
          "tree (when run from it), then the install directory; earlier directories\n"
          "shadow later ones.\n",
          f);
}

/* ---- lcem plugins ------------------------------------------------------- */

static const char *type_name(lcem_param_type t)
{
    switch (t) {
    case LCEM_PARAM_REAL: return "real";
    case LCEM_PARAM_INT: return "integer";
    case LCEM_PARAM_BOOL: return "boolean";
    case LCEM_PARAM_ENUM: return "choice";
    case LCEM_PARAM_FIELD2: return "field2";
    }
    return "?";
}

static void print_param(const lcem_param_spec *p)
{
    char a[40], b[40], def[128];
    switch (p->type) {
    case LCEM_PARAM_REAL:
    case LCEM_PARAM_INT: lcem_fmt_number(p->def, def, sizeof def); break;
    case LCEM_PARAM_BOOL: snprintf(def, sizeof def, "%s", p->def != 0 ? "true" : "false"); break;
    case LCEM_PARAM_ENUM:
        def[0] = '\'';
        if (!lcem_enum_name(p->choices, (int)p->def, def + 1, sizeof def - 2)) def[1] = '\0';
        strcat(def, "'");
        break;
    case LCEM_PARAM_FIELD2:
        snprintf(def, sizeof def, "{%s, %s}", lcem_fmt_number(p->def_vec[0], a, sizeof a),
                 lcem_fmt_number(p->def_vec[1], b, sizeof b));
        break;
    default: snprintf(def, sizeof def, "?");
    }
    if (p->flags & LCEM_PARAM_REQUIRED) snprintf(def, sizeof def, "required");
    printf("    %-14s %-8s %-8s default %-12s", p->key, type_name(p->type), p->unit && *p->unit ? p->unit : "1", def);
    if (p->type == LCEM_PARAM_REAL || p->type == LCEM_PARAM_INT)
        printf(" range %s%s, %s%s", (p->flags & LCEM_PARAM_MIN_OPEN) ? "(" : "[", lcem_fmt_number(p->min, a, sizeof a),
               lcem_fmt_number(p->max, b, sizeof b), (p->flags & LCEM_PARAM_MAX_OPEN) ? ")" : "]");
    else if (p->type == LCEM_PARAM_ENUM) {
        printf(" one of ");
        int n = lcem_enum_count(p->choices);
        for (int k = 0; k < n; k++) {
            char c[64];
            lcem_enum_name(p->choices, k, c, sizeof c);
            printf("%s'%s'", k ? ", " : "", c);
        }
    } else if (p->type == LCEM_PARAM_FIELD2) {
        printf(" constant {a, b} or function(X1, X2)%s", (p->flags & LCEM_PARAM_UNIT_VEC) ? ", normalised" : "");
    }
    printf("\n        %s\n", p->doc ? p->doc : "");
}

static void print_inputs(unsigned in)
{
    static const struct { unsigned bit; const char *name; } names[] = {
        {LCEM_IN_POS, "position"}, {LCEM_IN_GRAD, "deformation gradient"}, {LCEM_IN_CBAR, "Cbar"},
        {LCEM_IN_LAPX, "Laplacian of x"}, {LCEM_IN_EIG, "eigen-data of Cbar"}};
    int first = 1;
    for (size_t k = 0; k < sizeof names / sizeof names[0]; k++)
        if (in & names[k].bit) {
            printf("%s%s", first ? "" : ", ", names[k].name);
            first = 0;
        }
    if (first) printf("none");
}

static int cmd_plugins(void)
{
    lcem_registry *reg;
    lcem_error err;
    lcem_error_clear(&err);
    if (lcem_registry_create(&reg, NULL, &err) || lcem_registry_scan(reg, &err)) {
        fprintf(stderr, "lcem: %s\n", err.msg);
        return 1;
    }
    printf("lcem %s, plugin ABI %u, energy ABI %u, solver ABI %u\n", LCEM_VERSION_STRING, LCEM_PLUGIN_ABI_VERSION,
           LCEM_ENERGY_ABI_VERSION, LCEM_SOLVER_ABI_VERSION);
    printf("search path (earlier directories shadow later ones):\n");
    for (size_t k = 0; k < lcem_registry_dir_count(reg); k++) printf("  %zu. %s\n", k + 1, lcem_registry_dir(reg, k));
    if (lcem_registry_dir_count(reg) == 0) printf("  (none; set LCEM_PLUGIN_PATH)\n");
    size_t n = lcem_registry_count(reg);
    for (int kind = LCEM_PLUGIN_ENERGY; kind <= LCEM_PLUGIN_SOLVER; kind++) {
        printf("\n%s:\n", kind == LCEM_PLUGIN_ENERGY ? "energy terms" : "backends");
        int any = 0;
        for (size_t k = 0; k < n; k++) {
            const lcem_registry_item *it = lcem_registry_item_at(reg, k);
            if ((int)it->kind != kind || !it->ok) continue;
            any = 1;
            const lcem_plugin_handle *h = it->plugin;
            const char *twin = NULL;
            for (size_t j = 0; j < n; j++) {
                const lcem_registry_item *o = lcem_registry_item_at(reg, j);
                if (j != k && o->ok && o->kind == it->kind && o->level == it->level &&
                    strcmp(o->plugin->name, h->name) == 0)
                    twin = o->path;
            }
            printf("\n  %s%s  (%s)\n", h->name, it->shadowed ? "  [shadowed by an earlier directory]" : "", it->path);
            if (twin) printf("    ERROR: '%s' is also declared by %s in the same directory; lookups fail\n", h->name, twin);
            if (kind == LCEM_PLUGIN_ENERGY) {
                const lcem_energy_ops *o = &h->energy;
                printf("    %s\n    inputs: ", o->summary ? o->summary : "");
                print_inputs(o->inputs);
                printf("; Hessian: %s%s\n", (o->caps & LCEM_ENERGY_HESSIAN) ? "yes" : "no",
                       (o->caps & LCEM_ENERGY_LINEAR_IN_X) ? "; a load (linear in x)" : "");
                for (size_t f = 0; f < o->n_fields; f++)
                    printf("    output field %s (%d components, %s): %s\n", o->fields[f].name, o->fields[f].ncomp,
                           o->fields[f].unit ? o->fields[f].unit : "1", o->fields[f].doc ? o->fields[f].doc : "");
                if (o->n_params == 0) printf("    no parameters\n");
                for (size_t p = 0; p < o->n_params; p++) print_param(&o->params[p]);
            } else {
                const lcem_solver_ops *o = &h->solver;
                printf("    %s\n    needs: %s%s%s%s\n", o->summary ? o->summary : "",
                       (o->requires & LCEM_SOLVER_NEEDS_HESSIAN) ? "Hessians " : "gradients ",
                       (o->requires & LCEM_SOLVER_FULL_SPACE) ? "+ equality constraints " : "",
                       (o->requires & LCEM_SOLVER_NEEDS_DEFINITE) ? "+ no free rigid-body motion " : "",
                       (o->requires & LCEM_SOLVER_USES_MASS) ? "+ the mass matrix" : "");
                if (o->n_params == 0) printf("    no parameters\n");
                for (size_t p = 0; p < o->n_params; p++) print_param(&o->params[p]);
            }
        }
        if (!any) printf("  (none found)\n");
    }
    int refused = 0;
    for (size_t k = 0; k < n; k++) {
        const lcem_registry_item *it = lcem_registry_item_at(reg, k);
        if (it->ok) continue;
        if (!refused++) printf("\nrefused files:\n");
        printf("  %s\n", it->error);
    }
    const char *nb = LCEM_NOT_BUILT;
    if (*nb) {
        printf("\nnot built:\n");
        const char *p = nb;
        while (*p) {
            size_t len = strcspn(p, ",");
            printf("  %.*s\n", (int)len, p);
            p += len;
            while (*p == ',' || *p == ' ') p++;
        }
    }
    lcem_registry_destroy(&reg);
    return 0;
}

/* ---- lcem run / check ----------------------------------------------------- */

static lcem_lua_host *volatile sig_host;
static lua_State *volatile sig_L;

static void stop_hook(lua_State *L, lua_Debug *ar)
{
    (void)ar;
    lua_sethook(L, NULL, 0, 0);
    luaL_where(L, 0); /* in a hook, level 0 is the interrupted Lua function */
    lua_pushliteral(L, LCEM_LUA_INTERRUPTED_MSG);
    lua_concat(L, 2);
    lua_error(L);
}

/* First SIGINT: stop the running solve cleanly (or the script at its next
 * instruction); a second one gets the default action. */
static void on_sigint(int sig)
{
    (void)sig;
    signal(SIGINT, SIG_DFL);
    lcem_lua_host *h = sig_host;
    if (!h) return;
    h->interrupted = 1;
    lcem_scene *s = h->running;
    if (s)
        lcem_scene_interrupt(s);
    else if (sig_L)
        lua_sethook(sig_L, stop_hook, LUA_MASKCALL | LUA_MASKRET | LUA_MASKCOUNT, 1);
}

static int msghandler(lua_State *L)
{
    const char *msg = lua_tostring(L, 1);
    if (!msg) {
        if (luaL_callmeta(L, 1, "__tostring") && lua_type(L, -1) == LUA_TSTRING) return 1;
        msg = lua_pushfstring(L, "(error object is a %s value)", luaL_typename(L, 1));
    }
    luaL_traceback(L, L, msg, 1);
    return 1;
}

typedef struct run_info {
    const char *command;
    const char *script;
    const lcem_lua_host *host;
    const char *status;
    const char *message;
    int exit_code;
    double wall_time;
} run_info;

static void json_param_value(lcem_json *j, const char *key, const lcem_param_spec *s, const lcem_param_value *v,
                             const char *enum_name)
{
    switch (s->type) {
    case LCEM_PARAM_REAL: lcem_json_number(j, key, v->r); break;
    case LCEM_PARAM_INT: lcem_json_int(j, key, v->i); break;
    case LCEM_PARAM_BOOL: lcem_json_bool(j, key, (int)v->i); break;
    case LCEM_PARAM_ENUM: lcem_json_string(j, key, enum_name); break;
    case LCEM_PARAM_FIELD2:
        if (v->is_field) {
            lcem_json_string(j, key, "function");
        } else {
            lcem_json_begin_array(j, key);
            lcem_json_number(j, NULL, v->v[0]);
            lcem_json_number(j, NULL, v->v[1]);
            lcem_json_end_array(j);
        }
        break;
    default: lcem_json_null(j, key);
    }
}

static void json_pair(lcem_json *j, const char *key, double a, double b)
{
    lcem_json_begin_array(j, key);
    lcem_json_number(j, NULL, a);
    lcem_json_number(j, NULL, b);
    lcem_json_end_array(j);
}

static void json_mesh(lcem_json *j, const char *key, const lcem_rec_scene *s)
{
    lcem_json_begin_object(j, key);
    json_pair(j, "size", s->size[0], s->size[1]);
    lcem_json_begin_array(j, "cells");
    lcem_json_int(j, NULL, s->cells[0]);
    lcem_json_int(j, NULL, s->cells[1]);
    lcem_json_end_array(j);
    lcem_json_int(j, "nodes", s->nodes);
    lcem_json_int(j, "control_points", s->dofs / 3);
    lcem_json_int(j, "dofs", s->dofs);
    lcem_json_int(j, "elements", s->elements);
    lcem_json_end_object(j);
}

static const char *const edge_key[4] = {"left", "right", "bottom", "top"};

static int fill_json(lcem_json *j, void *ud, lcem_error *err)
{
    (void)err;
    const run_info *ri = ud;
    const lcem_run_record *r = &ri->host->record;
    lcem_json_begin_object(j, NULL);
    lcem_json_string(j, "lcem_version", LCEM_VERSION_STRING);
    lcem_json_string(j, "command", ri->command);
    lcem_json_string(j, "scenario", ri->script);
    lcem_json_string(j, "status", ri->status);
    lcem_json_string(j, "message", ri->message);
    lcem_json_int(j, "exit_code", ri->exit_code);
    lcem_json_number(j, "wall_time", ri->wall_time);

    lcem_json_begin_object(j, "parameters");
    for (size_t k = 0; k < r->n_params; k++) {
        const lcem_rec_param *p = &r->params[k];
        switch (p->type) {
        case 'n': lcem_json_number(j, p->key, p->num); break;
        case 'i': lcem_json_int(j, p->key, p->integer); break;
        case 'b': lcem_json_bool(j, p->key, (int)p->integer); break;
        default: lcem_json_string(j, p->key, p->str); break;
        }
    }
    lcem_json_end_object(j);
    lcem_json_begin_array(j, "overridden");
    for (size_t k = 0; k < r->n_params; k++)
        if (r->params[k].overridden) lcem_json_string(j, NULL, r->params[k].key);
    lcem_json_end_array(j);

    if (r->n_scenes)
        json_mesh(j, "mesh", &r->scenes[0]);
    else
        lcem_json_null(j, "mesh");

    lcem_json_begin_array(j, "scenes");
    for (size_t k = 0; k < r->n_scenes; k++) {
        const lcem_rec_scene *s = &r->scenes[k];
        lcem_json_begin_object(j, NULL);
        lcem_json_int(j, "index", (long long)k);
        json_mesh(j, "mesh", s);
        lcem_json_int(j, "quadrature", s->quad_degree);
        lcem_json_int(j, "threads", s->threads);
        lcem_json_number(j, "stress_scale", s->stress_scale);
        lcem_json_begin_array(j, "terms");
        for (int t = 0; t < s->nterms; t++) {
            lcem_json_begin_object(j, NULL);
            lcem_json_string(j, "label", s->term_label[t]);
            lcem_json_string(j, "plugin", s->term_plugin[t]);
            lcem_json_end_object(j);
        }
        lcem_json_end_array(j);
        lcem_json_begin_object(j, "boundary");
        for (int e = 0; e < 4; e++) lcem_json_string(j, edge_key[e], s->boundary[e]);
        lcem_json_end_object(j);
        lcem_json_bool(j, "pin", s->pin);
        lcem_json_end_object(j);
    }
    lcem_json_end_array(j);

    lcem_json_begin_array(j, "solves");
    for (size_t k = 0; k < r->n_solves; k++) {
        const lcem_rec_solve *s = &r->solves[k];
        lcem_json_begin_object(j, NULL);
        lcem_json_string(j, "stage", s->stage);
        lcem_json_int(j, "scene", s->scene);
        lcem_json_string(j, "backend", s->backend);
        lcem_json_begin_object(j, "options");
        for (size_t o = 0; o < s->n_opts && o < 32; o++)
            json_param_value(j, s->opt_spec[o].key, &s->opt_spec[o], &s->opts[o], s->opt_enum[o]);
        lcem_json_end_object(j);
        lcem_json_begin_object(j, "stopping");
        lcem_json_number(j, "gtol", s->gtol);
        lcem_json_number(j, "ftol", s->ftol);
        lcem_json_int(j, "max_iter", s->max_iter);
        lcem_json_int(j, "max_evals", s->max_evals);
        lcem_json_number(j, "max_time", s->max_time);
        lcem_json_end_object(j);
        lcem_json_string(j, "history", s->history[0] ? s->history : NULL);
        lcem_json_string(j, "status", s->status);
        lcem_json_int(j, "code", s->code);
        lcem_json_string(j, "message", s->message);
        lcem_json_int(j, "iterations", s->iterations);
        lcem_json_int(j, "evaluations", s->evaluations);
        lcem_json_int(j, "hessians", s->hessians);
        lcem_json_number(j, "wall_time", s->wall_time);
        lcem_json_int(j, "total_iterations", s->total_iterations);
        lcem_json_int(j, "total_evaluations", s->total_evaluations);
        lcem_json_int(j, "total_hessians", s->total_hessians);
        lcem_json_begin_array(j, "levels");
        for (int k = 0; k < s->n_levels && k < LCEM_MAX_LEVELS; k++) {
            const lcem_rec_level *lv = &s->level[k];
            lcem_json_begin_object(j, NULL);
            lcem_json_begin_array(j, "cells");
            lcem_json_int(j, NULL, lv->cells[0]);
            lcem_json_int(j, NULL, lv->cells[1]);
            lcem_json_end_array(j);
            lcem_json_string(j, "status", lv->status);
            lcem_json_int(j, "iterations", lv->iterations);
            lcem_json_int(j, "evaluations", lv->evaluations);
            lcem_json_int(j, "hessians", lv->hessians);
            lcem_json_number(j, "gtol", lv->gtol);
            lcem_json_number(j, "wall_time", lv->wall_time);
            lcem_json_number(j, "energy", lv->energy);
            lcem_json_end_object(j);
        }
        lcem_json_end_array(j);
        if (s->energy.nterms > 0) {
            lcem_json_begin_object(j, "energy");
            lcem_json_number(j, "total", s->energy.total);
            lcem_json_begin_object(j, "terms");
            for (int t = 0; t < s->energy.nterms; t++) lcem_json_number(j, s->energy.label[t], s->energy.term[t]);
            lcem_json_end_object(j);
            lcem_json_end_object(j);
            lcem_json_number(j, "gnorm", s->energy.gnorm);
            lcem_json_bool(j, "admissible", s->energy.admissible);
        } else {
            lcem_json_null(j, "energy");
            lcem_json_null(j, "gnorm");
            lcem_json_null(j, "admissible");
        }
        const lcem_rec_scene *sc = s->scene >= 0 && (size_t)s->scene < r->n_scenes ? &r->scenes[s->scene] : NULL;
        lcem_json_begin_object(j, "reactions");
        if (s->have_reaction && sc)
            for (int e = 0; e < 4; e++) {
                if (sc->bc_kind[e] == LCEM_BC_FREE) continue;
                lcem_json_begin_array(j, edge_key[e]);
                for (int c = 0; c < 3; c++) lcem_json_number(j, NULL, s->reaction[e][c]);
                lcem_json_end_array(j);
            }
        lcem_json_end_object(j);
        if (s->n_stability > 0) {
            lcem_json_begin_object(j, "stability");
            lcem_json_begin_array(j, "eigenvalues_N_per_m3");
            for (int k = 0; k < s->n_stability; k++) lcem_json_number(j, NULL, s->stability[k]);
            lcem_json_end_array(j);
            lcem_json_bool(j, "positive_definite", s->stability_definite);
            lcem_json_end_object(j);
        }
        if (strcmp(s->status, "checked") == 0) lcem_json_int(j, "check_failures", s->check_bad);
        lcem_json_end_object(j);
    }
    lcem_json_end_array(j);
    lcem_json_end_object(j);
    return 0;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Strip "stack traceback:..." for the one-line JSON message. */
static void first_part(const char *msg, char *buf, size_t size)
{
    const char *tb = strstr(msg, "\nstack traceback:");
    size_t len = tb ? (size_t)(tb - msg) : strlen(msg);
    if (len >= size) len = size - 1;
    memcpy(buf, msg, len);
    buf[len] = '\0';
}

static int cmd_run(const char *command, int argc, char **argv)
{
    const char *script = NULL, *json = NULL;
    int quiet = 0;
    double ckpt_every = 0;
    const char *ckpt_path = "lcem.checkpoint", *restart = NULL;
    const char **keys = calloc((size_t)argc + 1, sizeof *keys), **vals = calloc((size_t)argc + 1, sizeof *vals);
    char **owned = calloc((size_t)argc + 1, sizeof *owned);
    size_t nset = 0;
    int rc = 2;
    if (!keys || !vals || !owned) {
        fprintf(stderr, "lcem: out of memory\n");
        free(keys);
        free(vals);
        free(owned);
        return 1;
    }
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--set") == 0 || strncmp(a, "--set=", 6) == 0) {
            const char *kv = a[5] == '=' ? a + 6 : (i + 1 < argc ? argv[++i] : NULL);
            const char *eq = kv ? strchr(kv, '=') : NULL;
            if (!kv || !eq || eq == kv) {
                fprintf(stderr, "lcem: --set expects key=value, got '%s'\n", kv ? kv : "");
                goto usage_error;
            }
            char *k = malloc((size_t)(eq - kv) + 1);
            if (!k) {
                fprintf(stderr, "lcem: out of memory\n");
                rc = 1;
                goto done;
            }
            memcpy(k, kv, (size_t)(eq - kv));
            k[eq - kv] = '\0';
            owned[nset] = k;
            keys[nset] = k;
            vals[nset] = eq + 1;
            nset++;
        } else if (strcmp(a, "--json") == 0 || strncmp(a, "--json=", 7) == 0) {
            json = a[6] == '=' ? a + 7 : (i + 1 < argc ? argv[++i] : NULL);
            if (!json || !*json) {
                fprintf(stderr, "lcem: --json expects a file name\n");
                goto usage_error;
            }
        } else if (strcmp(a, "--quiet") == 0 || strcmp(a, "-q") == 0) {
            quiet = 1;
        } else if (strcmp(a, "--checkpoint-every") == 0 || strcmp(a, "--checkpoint") == 0 ||
                   strcmp(a, "--restart") == 0) {
            const char *v = i + 1 < argc ? argv[++i] : NULL;
            if (!v || !*v) {
                fprintf(stderr, "lcem: %s expects a value\n", a);
                goto usage_error;
            }
            if (strcmp(a, "--checkpoint-every") == 0) {
                char *end;
                ckpt_every = strtod(v, &end);
                if (*end || !(ckpt_every > 0) || !isfinite(ckpt_every)) {
                    fprintf(stderr, "lcem: --checkpoint-every expects a positive number of seconds, got '%s'\n", v);
                    goto usage_error;
                }
            } else if (strcmp(a, "--checkpoint") == 0) {
                ckpt_path = v;
            } else {
                restart = v;
            }
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "lcem: unknown option '%s'\n", a);
            goto usage_error;
        } else if (!script) {
            script = a;
        } else {
            fprintf(stderr, "lcem: more than one scenario given ('%s' and '%s')\n", script, a);
            goto usage_error;
        }
    }
    if (!script) {
        fprintf(stderr, "lcem: %s: no scenario file given\n", command);
        goto usage_error;
    }

    lcem_error err;
    lcem_error_clear(&err);
    /* Fail before a long run, not after it. */
    if (json && lcem_json_check_writable(json, &err)) {
        fprintf(stderr, "lcem: --json: %s\n", err.msg);
        rc = 1;
        goto done;
    }
    lcem_registry *reg = NULL;
    if (lcem_registry_create(&reg, NULL, &err)) {
        fprintf(stderr, "lcem: %s\n", err.msg);
        rc = 1;
        goto done;
    }
    lcem_lua_host host;
    memset(&host, 0, sizeof host);
    host.registry = reg;
    host.check_mode = strcmp(command, "check") == 0;
    host.check_out = stdout;
    host.quiet = quiet;
    host.checkpoint = ckpt_path;
    host.checkpoint_every = ckpt_every;
    host.restart = restart;
    host.set_keys = keys;
    host.set_values = vals;
    host.n_set = nset;

    lua_State *L = luaL_newstate();
    if (!L) {
        fprintf(stderr, "lcem: cannot create a Lua state (out of memory)\n");
        lcem_registry_destroy(&reg);
        rc = 1;
        goto done;
    }
    luaL_openlibs(L);
    lcem_lua_open(L, &host);
    /* arg = { [0] = script } as in the standalone interpreter */
    lua_createtable(L, 0, 1);
    lua_pushstring(L, script);
    lua_rawseti(L, -2, 0);
    lua_setglobal(L, "arg");

    sig_host = &host;
    sig_L = L;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_sigint;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);

    double t0 = now_s();
    char msg[LCEM_ERROR_MSG_MAX * 2] = "";
    const char *status = "ok";
    rc = 0;
    lua_pushcfunction(L, msghandler);
    int base = lua_gettop(L);
    if (luaL_loadfilex(L, script, "t") != LUA_OK) {
        /* the message already carries "file:line:" (or "cannot open ...") */
        snprintf(msg, sizeof msg, "%s", lua_tostring(L, -1));
        fprintf(stderr, "lcem: %s\n", msg);
        status = "failed";
        rc = 1;
    } else if (lua_pcall(L, 0, 0, base) != LUA_OK) {
        const char *m = lua_tostring(L, -1);
        snprintf(msg, sizeof msg, "%s", m ? m : "(error object is not a string)");
        fprintf(stderr, "lcem: %s\n", msg);
        if (host.interrupted) {
            status = "interrupted";
            rc = 130;
        } else {
            status = "failed";
            rc = 1;
        }
    } else if (nset > 0 && !host.record.have_params) {
        snprintf(msg, sizeof msg, "--set %s=%s: the scenario declares no parameters (it never calls lcem.parameters)",
                 keys[0], vals[0]);
        fprintf(stderr, "lcem: %s\n", msg);
        status = "failed";
        rc = 1;
    } else if (host.check_mode) {
        size_t nchecks = 0;
        for (size_t k = 0; k < host.record.n_solves; k++)
            if (strcmp(host.record.solves[k].status, "checked") == 0) nchecks++;
        if (nchecks == 0) {
            snprintf(msg, sizeof msg, "check: the scenario calls no scene:solve, so nothing was checked");
            status = "failed";
            rc = 1;
        } else if (host.n_check_bad > 0) {
            snprintf(msg, sizeof msg, "check: %d failed comparison%s in %zu check%s", host.n_check_bad,
                     host.n_check_bad == 1 ? "" : "s", nchecks, nchecks == 1 ? "" : "s");
            status = "failed";
            rc = 1;
        } else {
            snprintf(msg, sizeof msg, "check: %zu check%s passed", nchecks, nchecks == 1 ? "" : "s");
        }
        fprintf(stderr, "lcem: %s\n", msg);
    }
    lua_settop(L, 0);
    double wall = now_s() - t0;
    sigaction(SIGINT, &(struct sigaction){.sa_handler = SIG_DFL}, NULL);
    sig_L = NULL;

    if (json) {
        char one[LCEM_ERROR_MSG_MAX * 2];
        first_part(msg, one, sizeof one);
        run_info ri = {command, script, &host, status, rc == 0 && !host.check_mode ? NULL : one, rc, wall};
        lcem_error jerr;
        lcem_error_clear(&jerr);
        if (lcem_json_write_atomic(json, fill_json, &ri, &jerr)) {
            fprintf(stderr, "lcem: --json: %s\n", jerr.msg);
            if (rc == 0) rc = 1;
        }
    }
    /* Close the Lua state first: scenes (userdata) are destroyed in __gc. */
    lua_close(L);
    sig_host = NULL;
    lcem_run_record_free(&host.record);
    lcem_registry_destroy(&reg);
    goto done;

usage_error:
    fputc('\n', stderr);
    usage(stderr);
    rc = 2;
done:
    for (size_t k = 0; k < nset; k++) free(owned[k]);
    free(owned);
    free(keys);
    free(vals);
    return rc;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    const char *cmd = argv[1];
    if (strcmp(cmd, "--help") == 0 || strcmp(cmd, "-h") == 0 || strcmp(cmd, "help") == 0) {
        usage(stdout);
        return 0;
    }
    if (strcmp(cmd, "--version") == 0 || strcmp(cmd, "version") == 0) {
        printf("lcem %s (plugin ABI %u, energy ABI %u, solver ABI %u, %s)\n", LCEM_VERSION_STRING,
               LCEM_PLUGIN_ABI_VERSION, LCEM_ENERGY_ABI_VERSION, LCEM_SOLVER_ABI_VERSION, LUA_RELEASE);
        return 0;
    }
    if (strcmp(cmd, "plugins") == 0) {
        if (argc > 2) {
            fprintf(stderr, "lcem: plugins takes no arguments\n");
            return 2;
        }
        return cmd_plugins();
    }
    if (strcmp(cmd, "run") == 0 || strcmp(cmd, "check") == 0) return cmd_run(cmd, argc - 2, argv + 2);
    fprintf(stderr, "lcem: unknown command '%s'\n\n", cmd);
    usage(stderr);
    return 2;
}
