/*
 * core/io/fielddata.c - the FieldData of lcem's VTU files (see fielddata.h).
 */
#include "io/fielddata.h"

#include <stdio.h>
#include <string.h>

/* One parameter value of a term under its schema entry. */
static void param_value(lcem_vtu_meta *m, const char *name, const lcem_param_spec *sp, const lcem_param_value *v)
{
    switch (sp->type) {
    case LCEM_PARAM_REAL: lcem_vtu_meta_real(m, name, sp->unit, 1, &v->r); break;
    case LCEM_PARAM_INT:
    case LCEM_PARAM_BOOL: lcem_vtu_meta_int(m, name, 1, &v->i); break;
    case LCEM_PARAM_ENUM: lcem_vtu_meta_string(m, name, v->s); break;
    case LCEM_PARAM_FIELD1:
        if (v->is_field)
            lcem_vtu_meta_string(m, name, "function of (X1, X2)");
        else
            lcem_vtu_meta_real(m, name, sp->unit, 1, &v->r);
        break;
    case LCEM_PARAM_FIELD2:
        if (v->is_field)
            lcem_vtu_meta_string(m, name, "function of (X1, X2)");
        else
            lcem_vtu_meta_real(m, name, sp->unit, 2, v->v);
        break;
    default: break; /* strings and structured values are not plugin parameters */
    }
}

static void terms(lcem_vtu_meta *m, const lcem_scene *s, const lcem_eval_result *ev)
{
    char name[160];
    for (int t = 0; t < lcem_scene_term_count(s); t++) {
        const char *label = lcem_scene_term_label(s, t);
        const lcem_energy_ops *ops = lcem_scene_term_ops(s, t);
        const lcem_param_value *val = lcem_scene_term_values(s, t);
        const long long on = lcem_scene_term_enabled(s, t);
        snprintf(name, sizeof name, "term.%s.plugin", label);
        lcem_vtu_meta_string(m, name, ops->name);
        snprintf(name, sizeof name, "term.%s.enabled", label);
        lcem_vtu_meta_int(m, name, 1, &on);
        snprintf(name, sizeof name, "energy.%s", label);
        lcem_vtu_meta_real(m, name, "J", 1, &ev->term[t]);
        for (size_t k = 0; k < ops->n_params && val; k++) {
            snprintf(name, sizeof name, "param.%s.%s", label, ops->params[k].key);
            param_value(m, name, &ops->params[k], &val[k]);
        }
    }
}

/* The latest solve of scene `index` in the record, or NULL. */
static const lcem_rec_solve *latest_solve(const lcem_run_record *rec, int index)
{
    for (size_t k = rec->n_solves; k-- > 0;)
        if (rec->solves[k].scene == index) return &rec->solves[k];
    return NULL;
}

static void record_entries(lcem_vtu_meta *m, const lcem_run_record *rec, int index)
{
    char name[160];
    if (index >= 0 && (size_t)index < rec->n_scenes) {
        for (int e = 0; e < 4; e++) {
            snprintf(name, sizeof name, "boundary.%s", lcem_edge_names[e]);
            lcem_vtu_meta_string(m, name, rec->scenes[index].boundary[e]);
        }
        lcem_vtu_meta_string(m, "boundary.gauge", rec->scenes[index].gauge);
        const lcem_rec_scene *sc = &rec->scenes[index];
        if (sc->loop) { /* an unstructured mesh: what made it and its counts (record.h) */
            const long long ref = sc->refinements;
            lcem_vtu_meta_string(m, "mesh.source", sc->mesh_source);
            lcem_vtu_meta_int(m, "mesh.refinements", 1, &ref);
            lcem_vtu_meta_int(m, "mesh.triangles", 1, &sc->elements);
            lcem_vtu_meta_int(m, "mesh.vertices", 1, &sc->nodes);
            for (int k = 0; k <= LCEM_REC_MAX_VALENCE; k++) {
                snprintf(name, sizeof name, "mesh.extraordinary_vertices.valence_%d", k);
                if (sc->valence[k]) lcem_vtu_meta_int(m, name, 1, &sc->valence[k]);
            }
        }
    }
    const lcem_rec_solve *so = index >= 0 ? latest_solve(rec, index) : NULL;
    if (so) {
        const long long it = so->iterations;
        lcem_vtu_meta_string(m, "solve.stage", so->stage);
        lcem_vtu_meta_string(m, "solve.backend", so->backend);
        lcem_vtu_meta_string(m, "solve.status", so->status);
        lcem_vtu_meta_string(m, "solve.message", so->message);
        lcem_vtu_meta_int(m, "solve.iterations", 1, &it);
        lcem_vtu_meta_real(m, "solve.wall_time", "s", 1, &so->wall_time);
        lcem_vtu_meta_real(m, "solve.gnorm", NULL, 1, &so->energy.gnorm);
        lcem_vtu_meta_real(m, "solve.gtol", NULL, 1, &so->gtol);
    }
    for (size_t k = 0; k < rec->n_params; k++) {
        const lcem_rec_param *p = &rec->params[k];
        snprintf(name, sizeof name, "scenario.%s", p->key);
        if (p->type == 'n')
            lcem_vtu_meta_real(m, name, NULL, 1, &p->num);
        else if (p->type == 'i' || p->type == 'b')
            lcem_vtu_meta_int(m, name, 1, &p->integer);
        else
            lcem_vtu_meta_string(m, name, p->str);
    }
}

int lcem_fielddata_scene(lcem_vtu_meta *m, lcem_scene *s, const lcem_run_record *rec, int scene_index,
                         lcem_error *err)
{
    lcem_eval_result ev;
    int rc = lcem_scene_evaluate(s, &ev, NULL, err);
    if (rc) return rc;
    const lcem_scene_opts *so = lcem_scene_options(s);
    const long long cells[2] = {so->cells[0], so->cells[1]}, ncp = lcem_scene_ncontrol(s),
                    qd = so->quad_degree, adm = ev.admissible;
    lcem_vtu_meta_string(m, "lcem.version", LCEM_VERSION_STRING);
    if (!lcem_scene_is_loop(s)) lcem_vtu_meta_int(m, "mesh.cells", 2, cells);
    lcem_vtu_meta_real(m, "mesh.size", "m", 2, so->size);
    lcem_vtu_meta_int(m, "mesh.control_points", 1, &ncp);
    lcem_vtu_meta_int(m, "mesh.quadrature_degree", 1, &qd);
    lcem_vtu_meta_real(m, "energy.total", "J", 1, &ev.total);
    lcem_vtu_meta_int(m, "energy.admissible", 1, &adm);
    terms(m, s, &ev);
    if (rec) record_entries(m, rec, scene_index);
    return LCEM_OK;
}
