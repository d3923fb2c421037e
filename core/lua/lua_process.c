/*
 * core/lua/lua_process.c - what a scenario needs of the system, without a
 * shell: child processes, output files, the interruption.
 *
 *   lcem.spawn{ argv = {"gnuplot", "-e", "..."}, stdin = path, input = "text",
 *               stdout = path | true, stderr = path | true, cwd = dir,
 *               timeout = s }
 *       -> { ok, code, signal, timed_out, wall_time, stdout, stderr }
 *          or nil, message when the program cannot be started (not found)
 *       Runs argv[1] (searched in PATH) with the rest as its arguments; no
 *       string passes through a shell.  stdout/stderr: a file (the output
 *       rules of io/outfile.h; kept, also when the child fails,
 *       but not when lcem is interrupted while it runs) or true
 *       (captured, up to 64 KiB, returned as a string); stdin: a file, or
 *       `input` (the bytes of a string), else /dev/null.  The child runs in
 *       its own process group and dies with lcem.  A signal to lcem is
 *       forwarded to it (then SIGKILL after 5 s) and, once it has ended,
 *       raises the interruption; timeout: SIGTERM, then SIGKILL, and
 *       timed_out = true.  ok = the child exited with 0.
 *   lcem.output(path [, what | { what = ..., live = false }]) -> an output
 *       file, written atomically (live = true: in place, line by line, for a
 *       log that is watched while it grows):
 *       o:write(...)     as file:write (strings and numbers); o:flush()
 *       o:temporary()    the temporary's name, for a child to write (the
 *                        object's own stream is closed)
 *       o:close()        commit: the file appears, complete; returns path
 *       o:abort()        remove the temporary (also on __gc / __close)
 *   lcem.interrupted() -> "interrupted by SIGTERM" once a signal arrived, else nil
 */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include "lua/lua_binding.h"

#include "io/outfile.h"
#include "io/spawn.h"

#include <errno.h>
#include <lauxlib.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>

#define OUTPUT_MT "lcem.output"

/* ---- lcem.spawn ------------------------------------------------------------------ */

enum { S_ARGV, S_STDIN, S_INPUT, S_STDOUT, S_STDERR, S_CWD, S_TIMEOUT, S_NKEYS };

static const lcem_param_spec spawn_schema[S_NKEYS] = {
    [S_ARGV] = {.key = "argv", .type = LCEM_PARAM_ANY, .unit = "1", .flags = LCEM_PARAM_REQUIRED,
                .doc = "the program and its arguments, a list of strings"},
    [S_STDIN] = {.key = "stdin", .type = LCEM_PARAM_STRING, .unit = "1", .flags = LCEM_PARAM_FILE,
                 .doc = "a file the child reads as its standard input"},
    [S_INPUT] = {.key = "input", .type = LCEM_PARAM_STRING, .unit = "1",
                 .doc = "bytes the child reads as its standard input"},
    [S_STDOUT] = {.key = "stdout", .type = LCEM_PARAM_ANY, .unit = "1",
                  .doc = "a file for the child's standard output, or true to capture it"},
    [S_STDERR] = {.key = "stderr", .type = LCEM_PARAM_ANY, .unit = "1",
                  .doc = "a file for the child's standard error, or true to capture it"},
    [S_CWD] = {.key = "cwd", .type = LCEM_PARAM_STRING, .unit = "1", .flags = LCEM_PARAM_FILE,
               .doc = "the child's working directory"},
    [S_TIMEOUT] = {.key = "timeout", .type = LCEM_PARAM_REAL, .unit = "s", .def = 0, .min = 0, .max = 1e9,
                   .doc = "stop the child after this long (SIGTERM, then SIGKILL); 0 = none"},
};

/* The output and error streams: a file name or true. */
static void read_stream(lua_State *L, int t, const char *key, lcem_spawn_stream *s, const char *at)
{
    char val[64], what[64];
    int ty = lua_getfield(L, t, key);
    if (ty == LUA_TSTRING) {
        snprintf(what, sizeof what, "lcem.spawn: '%s'", key);
        s->path = lcem_lua_cstring(L, -1, 0, at, what);
        if (!*s->path) RAISE_AT(L, at, "lcem.spawn: '%s' is an empty file name", key);
    } else if (ty == LUA_TBOOLEAN) {
        s->capture = lua_toboolean(L, -1);
    } else if (ty != LUA_TNIL) {
        RAISE_AT(L, at, "lcem.spawn: '%s' must be a file name or true (capture), got %s", key,
                 lcem_lua_describe(L, -1, val, sizeof val));
    }
    lua_pop(L, 1); /* the string stays alive in the table */
}

/* argv: a non-empty list of strings, into a Lua-owned array (pushed). */
static const char **read_argv(lua_State *L, int t, const char *at)
{
    char val[64], what[64];
    if (lua_getfield(L, t, "argv") != LUA_TTABLE)
        RAISE_AT(L, at, "lcem.spawn: 'argv' must be a list of strings {program, arg, ...}, got %s",
                 lcem_lua_describe(L, -1, val, sizeof val));
    int at_idx = lua_gettop(L);
    lua_Integer n = luaL_len(L, at_idx);
    if (n < 1 || n > 4096) RAISE_AT(L, at, "lcem.spawn: 'argv' has %lld entries; give 1 to 4096", (long long)n);
    const char **argv = lua_newuserdatauv(L, sizeof(char *) * (size_t)(n + 1), 0);
    for (lua_Integer i = 1; i <= n; i++) {
        if (lua_rawgeti(L, at_idx, i) != LUA_TSTRING && lua_type(L, -1) != LUA_TNUMBER)
            RAISE_AT(L, at, "lcem.spawn: argv[%lld] must be a string, got %s", (long long)i,
                     lcem_lua_describe(L, -1, val, sizeof val));
        snprintf(what, sizeof what, "lcem.spawn: argv[%lld]", (long long)i);
        argv[i - 1] = lcem_lua_cstring(L, -1, 0, at, what);
        lua_rawseti(L, at_idx, i); /* a number becomes its string, kept by the table */
    }
    argv[n] = NULL;
    for (lua_Integer i = 1; i <= n; i++) {
        lua_rawgeti(L, at_idx, i);
        argv[i - 1] = lua_tostring(L, -1);
        lua_pop(L, 1);
    }
    if (!argv[0][0]) RAISE_AT(L, at, "lcem.spawn: argv[1] (the program) is empty");
    return argv;
}

static const char *signal_name(int sig)
{
    switch (sig) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    case SIGKILL: return "SIGKILL";
    case SIGSEGV: return "SIGSEGV";
    case SIGABRT: return "SIGABRT";
    case SIGHUP: return "SIGHUP";
    case SIGPIPE: return "SIGPIPE";
    case SIGBUS: return "SIGBUS";
    case SIGFPE: return "SIGFPE";
    default: return "a signal";
    }
}

static void push_spawn_result(lua_State *L, const lcem_spawn_result *r)
{
    lua_createtable(L, 0, 7);
    lua_pushboolean(L, r->exited && r->code == 0);
    lua_setfield(L, -2, "ok");
    if (r->exited) {
        lua_pushinteger(L, r->code);
        lua_setfield(L, -2, "code");
    }
    if (r->signal) {
        lua_pushstring(L, signal_name(r->signal));
        lua_setfield(L, -2, "signal");
    }
    lua_pushboolean(L, r->timed_out);
    lua_setfield(L, -2, "timed_out");
    lua_pushnumber(L, r->wall);
    lua_setfield(L, -2, "wall_time");
    if (r->out) {
        lua_pushlstring(L, r->out, r->out_len);
        lua_setfield(L, -2, "stdout");
    }
    if (r->err) {
        lua_pushlstring(L, r->err, r->err_len);
        lua_setfield(L, -2, "stderr");
    }
}

static int l_spawn(lua_State *L)
{
    lcem_lua_host *host = lcem_lua_get_host(L);
    char at[LCEM_LUA_WHERE_MAX];
    lcem_lua_where(L, 1, at, sizeof at);
    lcem_lua_expect_table(L, 1, "lcem.spawn", "{ argv = {...}, ... }", at);
    lua_settop(L, 1);
    lcem_lua_check_interrupt(L, host, "lcem.spawn", at);
    lcem_lua_params *p = lcem_lua_params_new(L, spawn_schema, S_NKEYS, "lcem.spawn"); /* 2 */
    lcem_lua_params_read(L, p, 1, NULL, 0, at);
    lcem_spawn_opts o = {.argv = read_argv(L, 1, at), /* 3, 4 */
                         .cwd = p->values[S_CWD].s,
                         .input = p->values[S_INPUT].s,
                         .in = {.path = p->values[S_STDIN].s},
                         .timeout = p->values[S_TIMEOUT].r,
                         .stop = &host->interrupted,
                         .stop_signal = &host->signal_number,
                         .child_pid = &host->child};
    if (o.input) o.input_len = strlen(o.input);
    if (o.input && o.in.path) RAISE_AT(L, at, "lcem.spawn: give 'stdin' (a file) or 'input' (bytes), not both");
    read_stream(L, 1, "stdout", &o.out, at);
    read_stream(L, 1, "stderr", &o.err, at);
    lcem_spawn_result r;
    lcem_error err;
    lcem_error_clear(&err);
    int rc = lcem_spawn_run(&o, &r, &err);
    if (host->interrupted) {
        lcem_spawn_result_free(&r);
        return RAISE_AT(L, at, "lcem.spawn '%s': %s", o.argv[0], lcem_lua_interrupt_text(host));
    }
    if (rc == LCEM_ERR_UNSUPPORTED) { /* cannot start it: the caller decides what that means */
        lua_pushnil(L);
        lua_pushstring(L, err.msg);
        return 2;
    }
    if (rc) return RAISE_AT(L, at, "lcem.spawn: %s", err.msg);
    push_spawn_result(L, &r);
    lcem_spawn_result_free(&r);
    return 1;
}

/* ---- lcem.output ----------------------------------------------------------------- */

typedef struct lua_output {
    lcem_outfile o;
    int open;    /* not yet committed or aborted */
    char what[64];
} lua_output;

static lua_output *check_output(lua_State *L, int open_needed)
{
    lua_output *u = luaL_checkudata(L, 1, OUTPUT_MT);
    if (open_needed && !u->open) luaL_error(L, "lcem.output '%s': already closed", u->o.shown);
    return u;
}

static int l_output(lua_State *L)
{
    char at[LCEM_LUA_WHERE_MAX], val[64];
    lcem_lua_where(L, 1, at, sizeof at);
    if (lua_type(L, 1) != LUA_TSTRING)
        return RAISE_AT(L, at, "lcem.output: expects a file name, got %s", lcem_lua_describe(L, 1, val, sizeof val));
    const char *path = lcem_lua_cstring(L, 1, 0, at, "lcem.output: the file name");
    const char *what = "output file";
    int live = 0;
    if (lua_type(L, 2) == LUA_TSTRING) {
        what = lua_tostring(L, 2);
    } else if (lua_type(L, 2) == LUA_TTABLE) {
        static const char *const keys[] = {"what", "live", NULL};
        lcem_lua_check_keys(L, 2, keys, "lcem.output", at);
        if (lua_getfield(L, 2, "what") == LUA_TSTRING) what = lua_tostring(L, -1);
        live = lua_getfield(L, 2, "live") == LUA_TBOOLEAN && lua_toboolean(L, -1);
        lua_pop(L, 2);
    } else if (!lua_isnoneornil(L, 2)) {
        return RAISE_AT(L, at, "lcem.output: the second argument must be a name or { what = ..., live = ... }, got %s",
                        lcem_lua_describe(L, 2, val, sizeof val));
    }
    lua_output *u = lua_newuserdatauv(L, sizeof *u, 0);
    memset(u, 0, sizeof *u);
    luaL_setmetatable(L, OUTPUT_MT);
    snprintf(u->what, sizeof u->what, "%s", what);
    lcem_error err;
    lcem_error_clear(&err);
    int rc = live ? lcem_outfile_open_live(&u->o, path, u->what, NULL, &err) : lcem_outfile_open(&u->o, path, u->what, &err);
    if (rc) return RAISE_AT(L, at, "lcem.output: %s", err.msg);
    u->open = 1;
    return 1;
}

static int output_write(lua_State *L)
{
    lua_output *u = check_output(L, 1);
    if (!u->o.f) return luaL_error(L, "lcem.output '%s': its temporary was handed to another writer", u->o.shown);
    int n = lua_gettop(L);
    for (int i = 2; i <= n; i++) {
        size_t len;
        const char *s = luaL_checklstring(L, i, &len);
        lcem_outfile_write(&u->o, s, len);
    }
    lua_settop(L, 1);
    return 1;
}

static int output_flush(lua_State *L)
{
    lua_output *u = check_output(L, 1);
    if (u->o.f && fflush(u->o.f) != 0 && !u->o.errnum) u->o.errnum = errno;
    lua_settop(L, 1);
    return 1;
}

static int output_temporary(lua_State *L)
{
    lua_output *u = check_output(L, 1);
    if (u->o.live) return luaL_error(L, "lcem.output '%s': a live file has no temporary", u->o.shown);
    lcem_error err;
    if (u->o.f && lcem_outfile_release(&u->o, &err)) {
        u->open = 0;
        return luaL_error(L, "lcem.output: %s", err.msg);
    }
    lua_pushstring(L, u->o.tmp);
    return 1;
}

static int output_close(lua_State *L)
{
    lua_output *u = check_output(L, 1);
    u->open = 0;
    lcem_error err;
    if (lcem_outfile_commit(&u->o, &err)) return luaL_error(L, "lcem.output: %s", err.msg);
    lua_pushstring(L, u->o.shown);
    return 1;
}

static int output_abort(lua_State *L)
{
    lua_output *u = check_output(L, 0);
    if (u->open) lcem_outfile_abort(&u->o);
    u->open = 0;
    return 0;
}

/* ---- lcem.interrupted ------------------------------------------------------------ */

static int l_interrupted(lua_State *L)
{
    const lcem_lua_host *h = lcem_lua_get_host(L);
    if (h->interrupted)
        lua_pushstring(L, lcem_lua_interrupt_text(h));
    else
        lua_pushnil(L);
    return 1;
}

/* ---- registration ---------------------------------------------------------------- */

static const lcem_lua_result_doc spawn_result[] = {
    {.key = "ok", .type = "boolean", .unit = "", .doc = "the child exited with code 0"},
    {.key = "code", .type = "integer", .unit = "1", .doc = "its exit code (absent if a signal ended it)"},
    {.key = "signal", .type = "string", .unit = "", .doc = "the signal that ended it, e.g. \"SIGKILL\", or absent"},
    {.key = "timed_out", .type = "boolean", .unit = "", .doc = "stopped after `timeout`"},
    {.key = "wall_time", .type = "number", .unit = "s", .doc = "how long it ran"},
    {.key = "stdout", .type = "string", .unit = "", .doc = "its captured standard output (stdout = true), up to 64 KiB"},
    {.key = "stderr", .type = "string", .unit = "", .doc = "its captured standard error (stderr = true), up to 64 KiB"},
};

static const lcem_lua_fn_doc fns[] = {
    {.name = "spawn", .fn = l_spawn,
     .call = "lcem.spawn{ argv = {\"gnuplot\", \"plot.gp\"}, stdout = \"out/log\" | true, ... } -> result | nil, message",
     .doc = "Run argv[1] (searched in PATH) with the rest of argv as its arguments; no string passes through a "
            "shell.  The child runs in its own process group and dies with lcem; a signal to lcem is forwarded "
            "to it (then SIGKILL after 5 s) and, once it has ended, raises the interruption.  Output files "
            "follow the rules of every output (parents created, written through symlinks, only regular files).  "
            "Returns nil and a message when the program cannot be started.",
     .keys = spawn_schema, .nkeys = S_NKEYS, .result = spawn_result, .nresult = LCEM_LUA_COUNT(spawn_result)},
    {.name = "output", .fn = l_output, .call = "lcem.output(path [, what | { what = \"...\", live = false }]) -> file",
     .doc = "An output file written atomically: it appears complete under its name at file:close() and never "
            "half-written (file:abort(), an error or garbage collection remove the temporary).  Methods: "
            "write(...) as io's file:write, flush(), temporary() (the temporary's name, for a child such as "
            "gnuplot to write; the object's own stream is closed), close() (commit; returns the path), abort().  "
            "live = true writes in place, one line per write, for a log watched while it grows.  `what` names "
            "the file in error messages."},
    {.name = "interrupted", .fn = l_interrupted, .call = "lcem.interrupted() -> \"interrupted by SIGTERM\" | nil",
     .doc = "Whether a SIGINT, SIGTERM or SIGHUP arrived (a scenario's own loop may stop early on it; the run "
            "ends as interrupted in any case)."},
};

const lcem_lua_fn_list lcem_lua_process_fns = {fns, LCEM_LUA_COUNT(fns)};

/* The metatable of lcem.output's objects. */
void lcem_lua_process_register(lua_State *L)
{
    static const luaL_Reg methods[] = {
        {"write", output_write},
        {"flush", output_flush},
        {"temporary", output_temporary},
        {"close", output_close},
        {"abort", output_abort},
        {NULL, NULL},
    };
    if (luaL_newmetatable(L, OUTPUT_MT)) {
        luaL_newlib(L, methods);
        lua_setfield(L, -2, "__index");
        lua_pushcfunction(L, output_abort);
        lua_setfield(L, -2, "__gc");
        lua_pushcfunction(L, output_abort);
        lua_setfield(L, -2, "__close");
    }
    lua_pop(L, 1);
}
