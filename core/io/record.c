/*
 * core/io/record.c - the record of a run and its JSON summary (see
 * record.h and docs/json.md).
 */
#include "io/record.h"

#include "fem/loop/loop.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "io/json.h"
#include "util/lcem_status.h"

void lcem_run_record_free(lcem_run_record *r)
{
    free(r->params);
    free(r->scenes);
    free(r->solves);
    memset(r, 0, sizeof *r);
}

/* Append one zeroed element to the array *p of *n. */
static void *grow(void **p, size_t *n, size_t elem, lcem_error *err)
{
    void *q = realloc(*p, (*n + 1) * elem);
    if (!q) {
        lcem_error_set(err, LCEM_ERR_NOMEM, "out of memory for the run record");
        return NULL;
    }
    memset((char *)q + *n * elem, 0, elem);
    *p = q;
    return (char *)q + (*n)++ * elem;
}

lcem_rec_param *lcem_record_add_param(lcem_run_record *r, lcem_error *err)
{
    return grow((void **)&r->params, &r->n_params, sizeof *r->params, err);
}

int lcem_record_add_scene(lcem_run_record *r, const lcem_scene *s, const char *const boundary[4], int *index,
                          lcem_error *err)
{
    lcem_rec_scene *o = grow((void **)&r->scenes, &r->n_scenes, sizeof *r->scenes, err);
    if (!o) return LCEM_ERR_NOMEM;
    *index = (int)r->n_scenes - 1;
    const lcem_scene_opts *so = lcem_scene_options(s);
    o->size[0] = so->size[0];
    o->size[1] = so->size[1];
    o->cells[0] = so->cells[0];
    o->cells[1] = so->cells[1];
    o->quad_degree = so->quad_degree;
    o->threads = so->threads;
    o->stress_scale = so->stress_scale;
    o->impose = so->impose;
    o->nodes = (long long)(so->cells[0] + 1) * (so->cells[1] + 1);
    o->dofs = 3 * (long long)lcem_scene_ncontrol(s);
    o->elements = 2LL * so->cells[0] * so->cells[1];
    const lcem_loop_net *net = lcem_scene_loop_net(s);
    if (net) {
        o->loop = 1;
        o->nodes = net->nphys;
        o->elements = net->nelem;
        o->refinements = lcem_scene_loop_depth(s);
        for (int v = 0; v < net->nphys; v++) {
            const int k = net->mesh->valence[v];
            if (k != 6 && k >= 0 && k <= LCEM_REC_MAX_VALENCE) o->valence[k]++;
        }
    }
    o->nterms = lcem_scene_term_count(s);
    for (int k = 0; k < o->nterms && k < LCEM_MAX_TERMS; k++) {
        snprintf(o->term_label[k], sizeof o->term_label[k], "%s", lcem_scene_term_label(s, k));
        snprintf(o->term_plugin[k], sizeof o->term_plugin[k], "%s", lcem_scene_term_ops(s, k)->name);
    }
    o->pin = so->pin;
    /* the gauge in force: pins for pin = true, none once an edge is prescribed */
    snprintf(o->gauge, sizeof o->gauge, "%s",
             lcem_scene_gauge_floats(s) ? "mean" : so->pin || so->gauge == LCEM_GAUGE_PINS ? "pins" : "none");
    for (int e = 0; e < 4; e++) {
        snprintf(o->boundary[e], sizeof o->boundary[e], "%s", boundary[e]);
        o->bc_kind[e] = lcem_scene_edge_kind(s, (lcem_edge)e);
    }
    return LCEM_OK;
}

int lcem_record_add_solve(lcem_run_record *r, int scene, const char *stage, const lcem_solve_opts *o, int *index,
                          lcem_error *err)
{
    lcem_rec_solve *rs = grow((void **)&r->solves, &r->n_solves, sizeof *r->solves, err);
    if (!rs) return LCEM_ERR_NOMEM;
    *index = (int)r->n_solves - 1;
    const lcem_solver_ops *b = o->backend;
    rs->scene = scene;
    snprintf(rs->stage, sizeof rs->stage, "%s", stage);
    snprintf(rs->backend, sizeof rs->backend, "%s", b->name);
    rs->opt_spec = b->params;
    rs->n_opts = b->n_params < 32 ? b->n_params : 32;
    for (size_t k = 0; k < rs->n_opts; k++) {
        rs->opts[k] = o->backend_values[k];
        if (b->params[k].type == LCEM_PARAM_ENUM) {
            snprintf(rs->opt_enum[k], sizeof rs->opt_enum[k], "%s", rs->opts[k].s ? rs->opts[k].s : "");
            rs->opts[k].s = NULL;
        }
    }
    rs->gtol = o->gtol;
    rs->ftol = o->ftol;
    rs->max_iter = o->max_iter;
    rs->max_evals = o->max_evals;
    rs->max_time = o->max_time;
    snprintf(rs->history, sizeof rs->history, "%s", o->history_csv ? o->history_csv : "");
    snprintf(rs->status, sizeof rs->status, "running");
    return LCEM_OK;
}

void lcem_record_energy(lcem_rec_energy *e, const lcem_scene *s, const lcem_eval_result *res)
{
    e->nterms = lcem_scene_term_count(s);
    e->total = res->total;
    e->gnorm = res->gnorm;
    e->admissible = res->admissible;
    for (int k = 0; k < e->nterms; k++) {
        snprintf(e->label[k], sizeof e->label[k], "%s", lcem_scene_term_label(s, k));
        e->term[k] = res->term[k];
    }
}

void lcem_record_set_mesh_source(lcem_run_record *r, int index, const char *source)
{
    if (index >= 0 && (size_t)index < r->n_scenes)
        snprintf(r->scenes[index].mesh_source, sizeof r->scenes[index].mesh_source, "%s", source ? source : "");
}

void lcem_record_add_mesh_boundary(lcem_run_record *r, int index, const char *name, const char *desc)
{
    if (index < 0 || (size_t)index >= r->n_scenes) return;
    lcem_rec_scene *o = &r->scenes[index];
    if (o->n_mbnd == LCEM_REC_MAX_MBND) {
        o->mbnd_more++;
        return;
    }
    snprintf(o->mbnd_name[o->n_mbnd], sizeof o->mbnd_name[0], "%s", name);
    snprintf(o->mbnd_desc[o->n_mbnd], sizeof o->mbnd_desc[0], "%s", desc);
    o->n_mbnd++;
}

static void record_level(lcem_rec_level *o, const lcem_level_result *lv)
{
    o->cells[0] = lv->cells[0];
    o->cells[1] = lv->cells[1];
    o->elements = lv->elements;
    snprintf(o->status, sizeof o->status, "%s", lv->skipped ? "skipped" : lcem_solver_status_key(lv->status));
    o->iterations = lv->iterations;
    o->evaluations = lv->evaluations;
    o->hessians = lv->hessians;
    o->gtol = lv->gtol;
    o->wall_time = lv->wall_time;
    o->energy = lv->energy;
}

void lcem_record_solve_result(lcem_rec_solve *rs, const lcem_scene *s, int status, const lcem_solve_result *res,
                              const char *msg)
{
    snprintf(rs->status, sizeof rs->status, "%s", lcem_solver_status_key(status));
    rs->code = status;
    rs->iterations = res->solver.iterations;
    rs->evaluations = res->solver.evaluations;
    rs->hessians = res->solver.hessians;
    rs->wall_time = res->wall_time;
    rs->total_iterations = res->total_iterations;
    rs->total_evaluations = res->total_evaluations;
    rs->total_hessians = res->total_hessians;
    rs->n_levels = res->n_levels < LCEM_MAX_LEVELS ? res->n_levels : LCEM_MAX_LEVELS;
    for (int k = 0; k < rs->n_levels; k++) record_level(&rs->level[k], &res->level[k]);
    memcpy(rs->reaction, res->reaction, sizeof rs->reaction);
    for (int k = 0; k < LCEM_NREACTION; k++) {
        const char *name = lcem_scene_reaction_name(s, k);
        snprintf(rs->reaction_name[k], sizeof rs->reaction_name[k], "%s", name ? name : "");
    }
    rs->have_reaction = res->have_reaction;
    snprintf(rs->message, sizeof rs->message, "%s", res->solver.message[0] ? res->solver.message : msg ? msg : "");
    lcem_record_energy(&rs->energy, s, &res->energy);
    rs->second_order = res->second_order;
    rs->n_escapes = res->n_escapes;
    memcpy(rs->escape, res->escape, sizeof rs->escape);
    rs->backend_runs = res->backend_runs;
    rs->gnorm_floor = res->gnorm_floor;
    rs->fnoise = res->fnoise;
}

void lcem_record_solve_failed(lcem_rec_solve *rs, int code, const char *status, const char *msg)
{
    snprintf(rs->status, sizeof rs->status, "%s", status);
    rs->code = code;
    snprintf(rs->message, sizeof rs->message, "%s", msg ? msg : "");
}

void lcem_record_finish(lcem_run_record *r, const char *status, int code, const char *msg)
{
    for (size_t i = 0; i < r->n_solves; i++) {
        lcem_rec_solve *rs = &r->solves[i];
        if (strcmp(rs->status, "running") != 0) continue;
        lcem_record_solve_failed(rs, code, status, msg);
        if (rs->n_levels > 0 || rs->scene < 0 || (size_t)rs->scene >= r->n_scenes) continue;
        rs->n_levels = 1;
        rs->level[0] = (lcem_rec_level){.cells = {r->scenes[rs->scene].cells[0], r->scenes[rs->scene].cells[1]},
                                        .gtol = rs->gtol, .energy = NAN};
        snprintf(rs->level[0].status, sizeof rs->level[0].status, "%s", status);
    }
}

void lcem_record_stability(lcem_run_record *r, int scene, const double *lam, int k, int definite)
{
    for (size_t i = r->n_solves; i-- > 0;)
        if (r->solves[i].scene == scene) {
            lcem_rec_solve *rs = &r->solves[i];
            rs->n_stability = k < 20 ? k : 20;
            for (int q = 0; q < rs->n_stability; q++) rs->stability[q] = lam[q];
            rs->stability_definite = definite;
            return;
        }
}

/* ---- the JSON summary --------------------------------------------------------- */

static void json_param_value(lcem_json *j, const char *key, const lcem_param_spec *s, const lcem_param_value *v,
                             const char *enum_name)
{
    switch (s->type) {
    case LCEM_PARAM_REAL: lcem_json_number(j, key, v->r); break;
    case LCEM_PARAM_FIELD1:
        if (v->is_field)
            lcem_json_string(j, key, "function");
        else
            lcem_json_number(j, key, v->r);
        break;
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

static void json_cells(lcem_json *j, const int cells[2])
{
    lcem_json_begin_array(j, "cells");
    lcem_json_int(j, NULL, cells[0]);
    lcem_json_int(j, NULL, cells[1]);
    lcem_json_end_array(j);
}

/* An unstructured mesh: what made it, its refinements and counts, its
 * extraordinary vertices by valence. */
static void json_loop_mesh(lcem_json *j, const lcem_rec_scene *s)
{
    lcem_json_string(j, "kind", "unstructured");
    lcem_json_string(j, "source", s->mesh_source);
    lcem_json_int(j, "refinements", s->refinements);
    lcem_json_int(j, "triangles", s->elements);
    lcem_json_int(j, "vertices", s->nodes);
    lcem_json_begin_object(j, "extraordinary_vertices");
    for (int k = 0; k <= LCEM_REC_MAX_VALENCE; k++) {
        char key[24];
        snprintf(key, sizeof key, "valence_%d", k);
        if (s->valence[k]) lcem_json_int(j, key, s->valence[k]);
    }
    lcem_json_end_object(j);
}

static void json_mesh(lcem_json *j, const char *key, const lcem_rec_scene *s)
{
    lcem_json_begin_object(j, key);
    lcem_json_begin_array(j, "size");
    lcem_json_number(j, NULL, s->size[0]);
    lcem_json_number(j, NULL, s->size[1]);
    lcem_json_end_array(j);
    if (s->loop)
        json_loop_mesh(j, s);
    else
        json_cells(j, s->cells);
    lcem_json_int(j, "nodes", s->nodes);
    lcem_json_int(j, "control_points", s->dofs / 3);
    lcem_json_int(j, "dofs", s->dofs);
    lcem_json_int(j, "elements", s->elements);
    lcem_json_end_object(j);
}

static void json_parameters(lcem_json *j, const lcem_run_record *r)
{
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
}

static void json_scene(lcem_json *j, const lcem_rec_scene *s, size_t index)
{
    lcem_json_begin_object(j, NULL);
    lcem_json_int(j, "index", (long long)index);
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
    lcem_json_begin_object(j, "boundary"); /* the rectangle's edges, or the mesh's named boundaries */
    if (s->loop)
        for (int k = 0; k < s->n_mbnd; k++) lcem_json_string(j, s->mbnd_name[k], s->mbnd_desc[k]);
    else
        for (int e = 0; e < 4; e++) lcem_json_string(j, lcem_edge_names[e], s->boundary[e]);
    lcem_json_end_object(j);
    if (s->mbnd_more) lcem_json_int(j, "boundaries_not_recorded", s->mbnd_more);
    lcem_json_bool(j, "pin", s->pin);
    lcem_json_string(j, "gauge", s->gauge);
    lcem_json_string(j, "impose", s->impose == LCEM_IMPOSE_WEAK ? "weak" : "strong");
    lcem_json_end_object(j);
}

static void json_levels(lcem_json *j, const lcem_rec_solve *s)
{
    lcem_json_begin_array(j, "levels");
    for (int k = 0; k < s->n_levels && k < LCEM_MAX_LEVELS; k++) {
        const lcem_rec_level *lv = &s->level[k];
        lcem_json_begin_object(j, NULL);
        if (lv->elements)
            lcem_json_int(j, "elements", lv->elements);
        else
            json_cells(j, lv->cells);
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
}

static void json_energy(lcem_json *j, const lcem_rec_energy *e)
{
    if (e->nterms <= 0) {
        lcem_json_null(j, "energy");
        lcem_json_null(j, "gnorm");
        lcem_json_null(j, "admissible");
        return;
    }
    lcem_json_begin_object(j, "energy");
    lcem_json_number(j, "total", e->total);
    lcem_json_begin_object(j, "terms");
    for (int t = 0; t < e->nterms; t++) lcem_json_number(j, e->label[t], e->term[t]);
    lcem_json_end_object(j);
    lcem_json_end_object(j);
    lcem_json_number(j, "gnorm", e->gnorm);
    lcem_json_bool(j, "admissible", e->admissible);
}

/* Reactions of the prescribed edges or mesh boundaries, then stability and
 * check results. */
static void json_solve_tail(lcem_json *j, const lcem_rec_solve *s, const lcem_rec_scene *sc)
{
    lcem_json_begin_object(j, "reactions");
    if (s->have_reaction && sc)
        for (int k = 0; k < LCEM_NREACTION; k++) {
            if (!s->reaction_name[k][0]) continue;
            lcem_json_begin_array(j, s->reaction_name[k]);
            for (int c = 0; c < 3; c++) lcem_json_number(j, NULL, s->reaction[k][c]);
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
}

/* The second-order check at the final point, the escapes, the rounding floor. */
static void json_second_order(lcem_json *j, const lcem_rec_solve *s)
{
    const lcem_second_order *so = &s->second_order;
    lcem_json_begin_object(j, "second_order");
    lcem_json_bool(j, "checked", so->checked);
    lcem_json_string(j, "method", so->checked ? so->method_name : NULL);
    lcem_json_string(j, "note", so->note[0] ? so->note : NULL);
    lcem_json_begin_array(j, "eigenvalues_N_per_m3");
    for (int k = 0; so->checked && k < so->k; k++) lcem_json_number(j, NULL, so->lam[k]);
    lcem_json_end_array(j);
    if (so->checked) {
        lcem_json_number(j, "lambda_min", so->lam[0]);
        lcem_json_number(j, "tolerance_N_per_m3", so->tol);
        lcem_json_int(j, "index", so->index);
    } else {
        lcem_json_null(j, "lambda_min");
        lcem_json_null(j, "tolerance_N_per_m3");
        lcem_json_null(j, "index");
    }
    lcem_json_bool(j, "minimum", so->minimum);
    lcem_json_bool(j, "certain", so->certain);
    lcem_json_bool(j, "rigid_modes_deflated", so->deflated);
    lcem_json_number(j, "time", so->time);
    lcem_json_bool(j, "certified", so->certified);
    if (so->certified)
        lcem_json_number(j, "certified_bound_N_per_m3", so->certified_bound);
    else
        lcem_json_null(j, "certified_bound_N_per_m3");
    lcem_json_end_object(j);
    lcem_json_begin_array(j, "escapes");
    for (int k = 0; k < s->n_escapes && k < LCEM_ESCAPE_MAX; k++) {
        const lcem_escape_event *e = &s->escape[k];
        lcem_json_begin_object(j, NULL);
        lcem_json_int(j, "iteration", e->iteration);
        lcem_json_number(j, "lambda_N_per_m3", e->lambda);
        lcem_json_int(j, "mode", e->mode);
        lcem_json_int(j, "sign", e->sign);
        lcem_json_number(j, "step_m", e->step);
        lcem_json_number(j, "energy_before", e->f_before);
        lcem_json_number(j, "energy_after", e->f_after);
        lcem_json_int(j, "evaluations", e->evaluations);
        lcem_json_end_object(j);
    }
    lcem_json_end_array(j);
    lcem_json_int(j, "backend_runs", s->backend_runs);
    if (s->gnorm_floor > 0) {
        lcem_json_begin_object(j, "rounding_floor");
        lcem_json_number(j, "gnorm", s->gnorm_floor);
        lcem_json_number(j, "energy_noise_J", s->fnoise);
        lcem_json_end_object(j);
    } else {
        lcem_json_null(j, "rounding_floor");
    }
}

static void json_solve(lcem_json *j, const lcem_rec_solve *s, const lcem_run_record *r)
{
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
    json_levels(j, s);
    json_energy(j, &s->energy);
    const lcem_rec_scene *sc = s->scene >= 0 && (size_t)s->scene < r->n_scenes ? &r->scenes[s->scene] : NULL;
    json_solve_tail(j, s, sc);
    if (strcmp(s->status, "checked") != 0 && strcmp(s->status, "running") != 0) json_second_order(j, s);
    lcem_json_end_object(j);
}

typedef struct json_doc {
    const lcem_run_record *r;
    const lcem_run_info *info;
} json_doc;

static int fill_json(lcem_json *j, void *ud, lcem_error *err)
{
    (void)err;
    const json_doc *d = ud;
    const lcem_run_record *r = d->r;
    lcem_json_begin_object(j, NULL);
    lcem_json_string(j, "lcem_version", LCEM_VERSION_STRING);
    lcem_json_string(j, "command", d->info->command);
    lcem_json_string(j, "scenario", d->info->script);
    lcem_json_string(j, "status", d->info->status);
    lcem_json_string(j, "message", d->info->message);
    lcem_json_int(j, "exit_code", d->info->exit_code);
    lcem_json_number(j, "wall_time", d->info->wall_time);
    json_parameters(j, r);
    if (r->n_scenes)
        json_mesh(j, "mesh", &r->scenes[0]);
    else
        lcem_json_null(j, "mesh");
    lcem_json_begin_array(j, "scenes");
    for (size_t k = 0; k < r->n_scenes; k++) json_scene(j, &r->scenes[k], k);
    lcem_json_end_array(j);
    lcem_json_begin_array(j, "solves");
    for (size_t k = 0; k < r->n_solves; k++) json_solve(j, &r->solves[k], r);
    lcem_json_end_array(j);
    lcem_json_end_object(j);
    return 0;
}

int lcem_record_write_json(const char *path, const lcem_run_record *r, const lcem_run_info *info, lcem_error *err)
{
    json_doc d = {.r = r, .info = info};
    return lcem_json_write_atomic(path, fill_json, &d, err);
}
