/*
 * tests/unit/test_plugin_loader.c - the plugin loader and the registry.
 *
 * Usage: test_plugin_loader DIR, where DIR holds the plugins built from
 * tests/inputs/plugins/ (lcem_energy_testterm.so, lcem_solver_testdescent.so,
 * lcem_energy_wrongabi.so, lcem_energy_noentry.so, lcem_energy_wrongkind.so,
 * lcem_energy_dupa.so, lcem_energy_dupb.so, lcem_energy_badschema.so,
 * lcem_energy_shortops.so).  Every refusal must name the file and, where
 * versions are involved, both versions.
 */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include "plugin/plugin_loader.h"
#include "../common/test_util.h"

#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define CHECK_HAS(msg, frag)                                                                  \
    do {                                                                                      \
        test_checks_++;                                                                       \
        if (!strstr((msg), (frag))) {                                                         \
            test_failures_++;                                                                 \
            fprintf(stderr, "%s:%d: message \"%s\" lacks \"%s\"\n", __FILE__, __LINE__, (msg), \
                    (frag));                                                                  \
        }                                                                                     \
    } while (0)

static char dir[2048];

static const char *plug(const char *file)
{
    static char buf[4][4096];
    static int k = 0;
    k = (k + 1) % 4;
    snprintf(buf[k], sizeof buf[k], "%s/%s", dir, file);
    return buf[k];
}

/* Open path expecting failure; check the message names the file and frags. */
static void refused(const char *file, lcem_plugin_kind kind, const char *f1, const char *f2)
{
    lcem_plugin_handle h;
    lcem_error err;
    lcem_error_clear(&err);
    const char *path = plug(file);
    int rc = lcem_plugin_open(path, kind, &h, &err);
    CHECK(rc == LCEM_ERR_PLUGIN);
    CHECK(err.code == LCEM_ERR_PLUGIN);
    CHECK_HAS(err.msg, path);
    if (f1) CHECK_HAS(err.msg, f1);
    if (f2) CHECK_HAS(err.msg, f2);
    fprintf(stderr, "  refused as expected: %s\n", err.msg);
}

static void test_open(void)
{
    lcem_plugin_handle h;
    lcem_error err;
    lcem_error_clear(&err);
    int rc = lcem_plugin_open(plug("lcem_energy_testterm.so"), LCEM_PLUGIN_ENERGY, &h, &err);
    if (rc) fprintf(stderr, "unexpected: %s\n", err.msg);
    CHECK(rc == 0);
    CHECK(h.kind == LCEM_PLUGIN_ENERGY);
    CHECK(h.name && strcmp(h.name, "testterm") == 0);
    CHECK(h.energy.n_params == 6);
    CHECK(h.energy.eval != NULL);
    CHECK(h.energy.struct_size == sizeof(lcem_energy_ops));

    rc = lcem_plugin_open(plug("lcem_solver_testdescent.so"), LCEM_PLUGIN_SOLVER, &h, &err);
    CHECK(rc == 0);
    CHECK(h.solver.minimize != NULL);
    CHECK(strcmp(h.name, "testdescent") == 0);

    refused("lcem_energy_wrongabi.so", LCEM_PLUGIN_ENERGY, "energy ABI 2", "this lcem speaks 1");
    refused("lcem_energy_noentry.so", LCEM_PLUGIN_ENERGY, "lcem_plugin_entry", "plugin ABI 1");
    refused("lcem_energy_missing.so", LCEM_PLUGIN_ENERGY, "cannot load", "plugin ABI 1");
    refused("lcem_energy_wrongkind.so", LCEM_PLUGIN_ENERGY, "is a solver plugin", "expected an energy");
    refused("lcem_energy_testterm.so", LCEM_PLUGIN_SOLVER, "is an energy plugin", "expected a solver");
    refused("lcem_energy_badschema.so", LCEM_PLUGIN_ENERGY, "parameter 'mu'", "default -1 outside");
    refused("lcem_energy_shortops.so", LCEM_PLUGIN_ENERGY, "needs at least", "energy ABI 1");
}

static void schema_bad(const lcem_param_spec *p, size_t n, const char *frag)
{
    lcem_error err;
    lcem_error_clear(&err);
    CHECK(lcem_schema_check(p, n, "plugin X", &err) == LCEM_ERR_PLUGIN);
    CHECK_HAS(err.msg, "plugin X");
    CHECK_HAS(err.msg, frag);
}

static void test_schema(void)
{
    lcem_param_spec dupkey[] = {{.key = "a", .type = LCEM_PARAM_REAL, .def = 0, .min = 0, .max = 1},
                                {.key = "a", .type = LCEM_PARAM_REAL, .def = 0, .min = 0, .max = 1}};
    schema_bad(dupkey, 2, "'a' declared twice");
    lcem_param_spec badtype[] = {{.key = "a", .type = (lcem_param_type)42}};
    schema_bad(badtype, 1, "unknown type 42");
    lcem_param_spec open_min[] = {
        {.key = "mu", .type = LCEM_PARAM_REAL, .def = 0, .min = 0, .max = 1, .flags = LCEM_PARAM_MIN_OPEN}};
    schema_bad(open_min, 1, "default 0 outside its range (0, 1]");
    lcem_param_spec dupchoice[] = {{.key = "m", .type = LCEM_PARAM_ENUM, .choices = "a|b|a"}};
    schema_bad(dupchoice, 1, "choice 'a' listed twice");
    lcem_param_spec enumdef[] = {{.key = "m", .type = LCEM_PARAM_ENUM, .def = 2, .choices = "a|b"}};
    schema_bad(enumdef, 1, "default choice index 2");
    lcem_param_spec zero_unit[] = {{.key = "n0", .type = LCEM_PARAM_FIELD2, .flags = LCEM_PARAM_UNIT_VEC}};
    schema_bad(zero_unit, 1, "zero vector");
    lcem_param_spec badkey[] = {{.key = "2x", .type = LCEM_PARAM_BOOL}};
    schema_bad(badkey, 1, "invalid key '2x'");
    lcem_param_spec intdef[] = {{.key = "k", .type = LCEM_PARAM_INT, .def = 1.5, .min = 0, .max = 3}};
    schema_bad(intdef, 1, "not an integer");
    /* REQUIRED parameters need no valid default. */
    lcem_param_spec req[] = {
        {.key = "mu", .type = LCEM_PARAM_REAL, .def = NAN, .min = 0, .max = 1, .flags = LCEM_PARAM_REQUIRED}};
    lcem_error err;
    CHECK(lcem_schema_check(req, 1, "plugin X", &err) == 0);

    char buf[16];
    CHECK(lcem_enum_count("isotropic|nematic") == 2);
    CHECK(lcem_enum_name("isotropic|nematic", 1, buf, sizeof buf) && strcmp(buf, "nematic") == 0);
    CHECK(!lcem_enum_name("isotropic|nematic", 2, buf, sizeof buf));
}

static void make_dir(char *tmpl) { CHECK(mkdtemp(tmpl) != NULL); }

static void link_in(const char *d, const char *file, const char *as)
{
    char to[4096];
    snprintf(to, sizeof to, "%s/%s", d, as ? as : file);
    CHECK(symlink(plug(file), to) == 0);
}

static void test_registry(void)
{
    char a[] = "/tmp/lcem_reg_a_XXXXXX", b[] = "/tmp/lcem_reg_b_XXXXXX";
    make_dir(a);
    make_dir(b);
    link_in(a, "lcem_energy_dupa.so", NULL);
    link_in(a, "lcem_energy_dupb.so", NULL);
    link_in(a, "lcem_energy_testterm.so", NULL);
    link_in(b, "lcem_energy_testterm.so", NULL);
    link_in(b, "lcem_energy_wrongabi.so", NULL);
    link_in(b, "lcem_solver_testdescent.so", NULL);

    char path[8300];
    snprintf(path, sizeof path, "%s:/nonexistent/lcem:%s:%s", a, b, a);
    lcem_registry_opts o = {.plugin_path = path, .use_env = 0, .use_builtin = 0};
    lcem_registry *r = NULL;
    lcem_error err;
    lcem_error_clear(&err);
    CHECK(lcem_registry_create(&r, &o, &err) == 0);
    CHECK(lcem_registry_dir_count(r) == 3); /* a repeated a is searched once */
    CHECK(lcem_registry_count(r) == 6);

    const lcem_plugin_handle *h = NULL;
    CHECK(lcem_registry_find(r, LCEM_PLUGIN_ENERGY, "testterm", &h, &err) == 0);
    CHECK(h && strcmp(h->name, "testterm") == 0);
    /* the earlier directory shadows the later one */
    int shadowed = 0, in_a = 0;
    for (size_t k = 0; k < lcem_registry_count(r); k++) {
        const lcem_registry_item *it = lcem_registry_item_at(r, k);
        if (it->ok && strcmp(it->plugin->name, "testterm") == 0) {
            if (it->level == 0) {
                in_a = (it->plugin == h);
                CHECK(!it->shadowed);
            } else {
                shadowed = it->shadowed;
            }
        }
    }
    CHECK(in_a);
    CHECK(shadowed);

    CHECK(lcem_registry_find(r, LCEM_PLUGIN_ENERGY, "dup", &h, &err) == LCEM_ERR_PLUGIN);
    CHECK_HAS(err.msg, "lcem_energy_dupa.so");
    CHECK_HAS(err.msg, "lcem_energy_dupb.so");
    CHECK_HAS(err.msg, "same directory");
    fprintf(stderr, "  duplicate: %s\n", err.msg);

    CHECK(lcem_registry_find(r, LCEM_PLUGIN_ENERGY, "wrongabi", &h, &err) == LCEM_ERR_PLUGIN);
    CHECK_HAS(err.msg, "lcem_energy_wrongabi.so: energy ABI 2, this lcem speaks 1");

    CHECK(lcem_registry_find(r, LCEM_PLUGIN_ENERGY, "frozn", &h, &err) == LCEM_ERR_PLUGIN);
    CHECK_HAS(err.msg, "no energy term 'frozn' (searched: ");
    CHECK_HAS(err.msg, a);
    CHECK_HAS(err.msg, b);
    CHECK_HAS(err.msg, "known: dup, testterm");
    fprintf(stderr, "  missing: %s\n", err.msg);

    CHECK(lcem_registry_find(r, LCEM_PLUGIN_ENERGY, "testtrem", &h, &err) == LCEM_ERR_PLUGIN);
    CHECK_HAS(err.msg, "did you mean 'testterm'?");

    const lcem_solver_ops *so = NULL;
    CHECK(lcem_registry_solver(r, "testdescent", &so, &err) == 0);
    CHECK(so && so->minimize);
    CHECK(lcem_registry_solver(r, "testterm", &so, &err) == LCEM_ERR_PLUGIN);
    CHECK_HAS(err.msg, "no backend 'testterm'");

    lcem_registry_destroy(&r);
    CHECK(r == NULL);

    char cmd[9000];
    snprintf(cmd, sizeof cmd, "rm -rf '%s' '%s'", a, b);
    CHECK(system(cmd) == 0);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s DIR-OF-TEST-PLUGINS\n", argv[0]);
        return 2;
    }
    if (!realpath(argv[1], dir)) {
        fprintf(stderr, "%s: no such directory\n", argv[1]);
        return 1;
    }
    test_open();
    test_schema();
    test_registry();
    return test_summary("test_plugin_loader");
}
