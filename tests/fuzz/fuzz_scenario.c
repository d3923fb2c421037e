/*
 * tests/fuzz/fuzz_scenario.c - libFuzzer harness for the scenario loader:
 * the input bytes are a Lua scenario, run through the same path as
 * `lcem run` (luaL_loadbufferx text-only, lua_pcall, the `lcem` module with
 * its validation against the plugins' schemas).  Any crash, leak or
 * sanitizer report is a bug; Lua errors are the expected outcome.
 *
 * Guards so that a fuzzed script stays a test of the loader, not of the
 * machine: no io/os/package.loadlib (the `os` and `io` tables are removed
 * after the standard libraries are opened), an instruction budget via a
 * count hook, a memory cap through the allocator, meshes capped at 2000
 * cells, and no minimisation or file output (scene:solve, write, write_pvd,
 * stability raise): those are C time the Lua hook cannot bound, and they
 * are tested elsewhere.  Validation, scene construction, boundary fits and
 * evaluation all run for real.
 */
#include <lauxlib.h>
#include <lua.h>
#include <lualib.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "lua/lua_lcem.h"
#include "plugin/plugin_loader.h"

#define FUZZ_LUA_MEM (64u << 20) /* bytes the Lua state may hold */
#define FUZZ_STEPS 200000        /* VM instructions (in units of 1000) */

typedef struct budget {
    size_t used;
} budget;

static void *fuzz_alloc(void *ud, void *ptr, size_t osize, size_t nsize)
{
    budget *b = ud;
    if (!ptr) osize = 0;
    if (nsize == 0) {
        b->used -= osize;
        free(ptr);
        return NULL;
    }
    if (nsize > osize && b->used + (nsize - osize) > FUZZ_LUA_MEM) return NULL;
    void *p = realloc(ptr, nsize);
    if (p) b->used += nsize - osize;
    return p;
}

static void hook(lua_State *L, lua_Debug *ar)
{
    (void)ar;
    luaL_error(L, "fuzz: instruction budget exhausted");
}

static lcem_registry *registry(void)
{
    static lcem_registry *reg; /* one per process: plugins are never unloaded */
    if (!reg) {
        lcem_error err;
        if (lcem_registry_create(&reg, NULL, &err) || lcem_registry_scan(reg, &err)) abort();
    }
    return reg;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    budget b = {0};
    lua_State *L = lua_newstate(fuzz_alloc, &b);
    if (!L) return 0;
    luaL_openlibs(L);
    lua_pushnil(L);
    lua_setglobal(L, "os");
    lua_pushnil(L);
    lua_setglobal(L, "io");
    lua_pushnil(L);
    lua_setglobal(L, "dofile");
    lua_pushnil(L);
    lua_setglobal(L, "loadfile");
    lcem_lua_host host;
    memset(&host, 0, sizeof host);
    host.registry = registry();
    host.quiet = 1;
    lcem_lua_open(L, &host);
    static const char prelude[] =
        "local lcem = require 'lcem'\n"
        "local make = lcem.scene\n"
        "local function size(c)\n"
        "  if type(c) == 'string' then local a, b = c:match('^(%d+)x(%d+)$'); return tonumber(a), tonumber(b) end\n"
        "  if type(c) == 'table' then return tonumber(c[1]), tonumber(c[2]) end\n"
        "end\n"
        "lcem.scene = function(t)\n"
        "  if type(t) == 'table' then\n"
        "    local a, b = size(t.cells or '400x160')\n"
        "    if a and b and a * b > 2000 then error('fuzz: mesh capped at 2000 cells') end\n"
        "  end\n"
        "  local s = make(t)\n"
        "  local idx = getmetatable(s).__index\n"
        "  for _, m in ipairs { 'solve', 'write', 'write_pvd', 'stability' } do\n"
        "    idx[m] = function() error('fuzz: scene:' .. m .. ' disabled') end\n"
        "  end\n"
        "  return s\n"
        "end\n";
    if (luaL_dostring(L, prelude) != LUA_OK) abort();
    lua_sethook(L, hook, LUA_MASKCOUNT, FUZZ_STEPS * 1000);
    if (luaL_loadbufferx(L, (const char *)data, size, "@fuzz.lua", "t") == LUA_OK) lua_pcall(L, 0, 0, 0);
    lua_close(L);
    lcem_run_record_free(&host.record);
    return 0;
}
