/*
 * tests/unit/test_json.c - the JSON writer (escaping, nesting, numbers,
 * misuse) and the atomic file writer (never a partial file).
 */
#include "io/json.h"
#include "../common/test_util.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static char *slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    static char buf[8192];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    buf[n] = '\0';
    fclose(f);
    return buf;
}

static int fill_ok(lcem_json *j, void *ud, lcem_error *err)
{
    (void)err;
    lcem_json_begin_object(j, NULL);
    lcem_json_string(j, "name", (const char *)ud);
    lcem_json_number(j, "x", 0.1);
    lcem_json_number(j, "inf", INFINITY);
    lcem_json_int(j, "n", -42);
    lcem_json_bool(j, "b", 1);
    lcem_json_begin_array(j, "a");
    lcem_json_number(j, NULL, 1e-12);
    lcem_json_null(j, NULL);
    lcem_json_begin_object(j, NULL);
    lcem_json_end_object(j);
    lcem_json_end_array(j);
    lcem_json_end_object(j);
    return 0;
}

static int fill_fail(lcem_json *j, void *ud, lcem_error *err)
{
    (void)ud;
    lcem_json_begin_object(j, NULL);
    lcem_json_string(j, "partial", "yes");
    return lcem_error_set(err, LCEM_ERR_INVALID, "fill failed on purpose");
}

static int fill_misuse(lcem_json *j, void *ud, lcem_error *err)
{
    (void)ud;
    (void)err;
    lcem_json_begin_array(j, NULL);
    lcem_json_number(j, "key-in-array", 1.0);
    lcem_json_end_array(j);
    return 0;
}

int main(void)
{
    char dir[] = "/tmp/lcem_json_XXXXXX";
    CHECK(mkdtemp(dir) != NULL);
    char path[256];
    snprintf(path, sizeof path, "%s/out.json", dir);
    lcem_error err;
    lcem_error_clear(&err);

    CHECK(lcem_json_check_writable(path, &err) == 0);
    CHECK(lcem_json_write_atomic(path, fill_ok, "a \"q\" \\ \n\t\x01 ü", &err) == 0);
    const char *s = slurp(path);
    CHECK(s != NULL);
    if (s) {
        CHECK(strstr(s, "\"name\": \"a \\\"q\\\" \\\\ \\n\\t\\u0001 ü\"") != NULL);
        CHECK(strstr(s, "\"x\": 0.1,") != NULL);
        CHECK(strstr(s, "\"inf\": null") != NULL);
        CHECK(strstr(s, "\"n\": -42") != NULL);
        CHECK(strstr(s, "\"b\": true") != NULL);
        CHECK(strstr(s, "1e-12") != NULL);
        CHECK(strstr(s, "{}") != NULL);
        CHECK(s[strlen(s) - 1] == '\n');
    }
    char before[8192];
    snprintf(before, sizeof before, "%s", s ? s : "");

    /* a failing fill leaves the old file as it was, and no temporary */
    CHECK(lcem_json_write_atomic(path, fill_fail, NULL, &err) == LCEM_ERR_INVALID);
    s = slurp(path);
    CHECK(s && strcmp(s, before) == 0);
    CHECK(lcem_json_write_atomic(path, fill_misuse, NULL, &err) == LCEM_ERR_INTERNAL);
    s = slurp(path);
    CHECK(s && strcmp(s, before) == 0);
    char cmd[512];
    snprintf(cmd, sizeof cmd, "test $(ls -A '%s' | wc -l) -eq 1", dir);
    CHECK(system(cmd) == 0);

    /* an unwritable place is reported with the path */
    CHECK(lcem_json_check_writable("/dev/null/x.json", &err) == LCEM_ERR_IO);
    CHECK(strstr(err.msg, "/dev/null") != NULL && strstr(err.msg, "not a directory") != NULL);
    CHECK(lcem_json_write_atomic("/dev/null", fill_ok, "", &err) == LCEM_ERR_IO);
    CHECK(strstr(err.msg, "character device") != NULL);
    /* a missing directory is created */
    char deep[600];
    snprintf(deep, sizeof deep, "%s/new/sub/x.json", dir);
    CHECK(lcem_json_check_writable(deep, &err) == 0);
    CHECK(lcem_json_write_atomic(deep, fill_ok, "", &err) == 0);

    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    CHECK(system(cmd) == 0);
    return test_summary("test_json");
}
