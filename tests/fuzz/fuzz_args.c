/* libFuzzer target for the key=value parser (lua/activeshell/args.lua),
 * run in a Lua state with the binding's module (`make fuzz`). The input is split at newlines into
 * arguments; the parser must either give every parameter a value of its
 * declared type (integers as integers, finite floats, strings, booleans)
 * or raise its own one-line usage error; any other error or a wrong type
 * aborts. The Lua interpreter is not instrumented, so a line hook feeds
 * libFuzzer the (previous line, line) pairs of the parser as coverage. */
#include <lauxlib.h>
#include <lua.h>
#include <lualib.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

__attribute__((used, section("__libfuzzer_extra_counters"))) static uint8_t counters[1 << 12];
static lua_State *L;
static int checker_ref, prev_line;

static void line_hook(lua_State *l, lua_Debug *ar)
{
    (void)l;
    unsigned k = ((unsigned)prev_line * 131u + (unsigned)ar->currentline) & (sizeof counters - 1);
    if (counters[k] < 255) counters[k]++;
    prev_line = ar->currentline;
}

static const char *checker =
    "package.path = 'lua/?.lua;lua/?/init.lua;' .. package.path -- (args.lua requires activeshell.util)\n"
    "local parse = dofile('lua/activeshell/args.lua')\n"
    "local HELP = {}\n"
    "print = function() end\n"
    "os.exit = function() error(HELP, 0) end\n"
    "local spec = { n = { 10, 'an integer' }, p = { 0.05, 'a float' }, name = { 'x', 'a string' },\n"
    "  flag = { false, 'a boolean' } }\n"
    "local function finite(v) return v == v and v ~= math.huge and v ~= -math.huge end\n"
    "return function(list)\n"
    "  local ok, r = pcall(parse, spec, list)\n"
    "  if not ok then\n"
    "    if r == HELP then return nil end\n"
    "    if type(r) == 'table' and type(r.message) == 'string' and r.usage and not r.message:find('\\n') then\n"
    "      return nil end\n"
    "    return 'not a usage error: ' .. tostring(type(r) == 'table' and r.message or r)\n"
    "  end\n"
    "  if math.type(r.n) ~= 'integer' then return 'n is ' .. tostring(r.n) end\n"
    "  if math.type(r.p) ~= 'float' or not finite(r.p) then return 'p is ' .. tostring(r.p) end\n"
    "  if type(r.name) ~= 'string' then return 'name is ' .. tostring(r.name) end\n"
    "  if type(r.flag) ~= 'boolean' then return 'flag is ' .. tostring(r.flag) end\n"
    "  for k in pairs(r) do if spec[k] == nil then return 'unknown key ' .. tostring(k) end end\n"
    "end\n";

int luaopen_activeshell_core(lua_State *L); /* src/lua/lua_module.c */

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc, (void)argv;
    L = luaL_newstate();
    luaL_openlibs(L);
    luaL_getsubtable(L, LUA_REGISTRYINDEX, LUA_PRELOAD_TABLE); /* as the program does (src/app/main.c) */
    lua_pushcfunction(L, luaopen_activeshell_core);
    lua_setfield(L, -2, "activeshell.core");
    lua_pop(L, 1);
    if (luaL_loadstring(L, checker) || lua_pcall(L, 0, 1, 0)) {
        fprintf(stderr, "fuzz_args: %s (run from the repository root)\n", lua_tostring(L, -1));
        exit(1);
    }
    checker_ref = luaL_ref(L, LUA_REGISTRYINDEX);
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 4096) return 0;
    lua_rawgeti(L, LUA_REGISTRYINDEX, checker_ref);
    lua_newtable(L);
    size_t start = 0;
    int n = 0;
    for (size_t i = 0; i <= size; i++)
        if (i == size || data[i] == '\n') {
            lua_pushlstring(L, (const char *)data + start, i - start);
            lua_rawseti(L, -2, ++n);
            start = i + 1;
        }
    prev_line = 0;
    lua_sethook(L, line_hook, LUA_MASKLINE, 0);
    int rc = lua_pcall(L, 1, 1, 0);
    lua_sethook(L, NULL, 0, 0);
    if (rc != LUA_OK || !lua_isnil(L, -1)) {
        fprintf(stderr, "fuzz_args: %s\n", lua_tostring(L, -1));
        abort();
    }
    lua_pop(L, 1);
    static unsigned runs;
    if (++runs % 256 == 0) lua_gc(L, LUA_GCCOLLECT, 0); /* keeps the state small */
    return 0;
}
