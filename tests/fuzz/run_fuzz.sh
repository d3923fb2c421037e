#!/usr/bin/env bash
# tests/fuzz/run_fuzz.sh BUILD_DIR SECONDS - build the scenario-loader
# fuzzer with clang (libFuzzer + ASan + UBSan) and run it for SECONDS from
# the seed corpus (the repository's own scenarios).  Exit 0: no crash;
# 77: no clang/libFuzzer here (skipped); anything else: a finding.
set -u
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/../.." && pwd)
out=${1:-build-fuzz}
secs=${2:-60}
command -v clang >/dev/null 2>&1 || { echo "fuzz: no clang, skipped"; exit 77; }
mkdir -p "$out"
echo 'int LLVMFuzzerTestOneInput(const unsigned char *d, unsigned long n) { (void)d; (void)n; return 0; }' > "$out/probe.c"
clang -fsanitize=fuzzer "$out/probe.c" -o "$out/probe" >/dev/null 2>&1 || { echo "fuzz: no libFuzzer runtime (libclang-rt-14-dev), skipped"; exit 77; }
# the plugins the scenarios name, from the normal build
plugdir="$top/build/plugins"
[ -d "$plugdir" ] || { echo "fuzz: build/plugins missing (build lcem first)"; exit 1; }
# every core source but the CLI (the harness has libFuzzer's main), at any
# depth (core/fem/loop/ is part of the core), so a new core file cannot be
# forgotten here
srcs=()
incs=("-I$top/core/include" "-I$top/core")
while IFS= read -r f; do srcs+=("$f"); done < <(find "$top/core" -name '*.c' -not -path "$top/core/include/*" \
  -not -path "$top/core/cli/*" | LC_ALL=C sort)
flags=(-std=c11 -g -O1 -D_GNU_SOURCE "${incs[@]}" $(pkg-config --cflags lua5.4)
       "-DLCEM_BUILD_ROOT=\"/nonexistent\"" "-DLCEM_BUILD_PLUGIN_DIR=\"$plugdir\""
       "-DLCEM_INSTALL_PLUGIN_DIR=\"$plugdir\"" "-DLCEM_SOURCE_SHARE_DIR=\"$top/share\""
       "-DLCEM_INSTALL_SHARE_DIR=\"$top/share\"" "-DLCEM_NOT_BUILT=\"\""
       -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
libs=($(pkg-config --libs lua5.4) $(pkg-config --libs zlib) -lm -ldl -lpthread)
if [ -f /usr/include/suitesparse/cholmod.h ]; then flags+=(-DLCEM_HAVE_CHOLMOD); libs+=(-lcholmod); fi
clang "${flags[@]}" "${srcs[@]}" "$here/fuzz_scenario.c" "${libs[@]}" -o "$out/fuzz_scenario" ||
  { echo "fuzz: build failed"; exit 1; }
corpus="$out/corpus"
mkdir -p "$corpus"
cp "$top"/tests/inputs/*.lua "$top"/scripts/*.lua "$corpus"/ 2>/dev/null
export LCEM_PLUGIN_PATH="$plugdir"
ASAN_OPTIONS=detect_leaks=1 "$out/fuzz_scenario" -max_total_time="$secs" -rss_limit_mb=2048 -timeout=20 \
  -max_len=4096 "$corpus" > "$out/fuzz.log" 2>&1
rc=$?
tail -n 5 "$out/fuzz.log"
exit $rc
