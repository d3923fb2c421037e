#!/bin/sh
# tools/make_docs_benchmarks.sh - regenerate docs/benchmarks.md and docs/img/bench_*.png.
#
#   bash tools/make_docs_benchmarks.sh [BUILD_DIR]
#
# Runs `BUILD_DIR/core/lcem run scripts/bench/paper.lua` (defaults below, small
# enough for about 15 minutes on a 2-core machine; add options with
# BENCH_SET="--set resolutions=100x40,200x80 --set max_time=120"; the output
# directory is BENCH_OUT, default out/bench), then
# BUILD_DIR/tests/bench_assembly at the finest mesh for the assembly throughput,
# and draws the plots with gnuplot from the CSV/DAT files the bench writes.
# Everything in docs/benchmarks.md except the prose comes from that run.
set -eu
build=${1:-build}
cd "$(dirname "$0")/.."
lcem=$build/core/lcem
[ -x "$lcem" ] || { echo "make_docs_benchmarks: $lcem not built (ninja -C $build)" >&2; exit 1; }
command -v gnuplot >/dev/null || { echo "make_docs_benchmarks: gnuplot not found (apt-get install gnuplot-nox)" >&2; exit 1; }

# Run from a snapshot of the executable, the plugins and the Lua modules: a
# rebuild of the build tree during the run (other work on the same checkout)
# would otherwise swap the binary under the bench or fail a child with
# "Permission denied" while the linker writes it.
snap=$(mktemp -d "${TMPDIR:-/tmp}/lcem_bench.XXXXXX")
trap 'rm -rf "$snap"' EXIT
mkdir -p "$snap/plugins" "$snap/share"
cp "$lcem" "$snap/lcem"
cp "$build"/plugins/lcem_*.so "$snap/plugins/"
cp -r share/lcem "$snap/share/"
export LCEM_PLUGIN_PATH="$snap/plugins"
export LUA_PATH="$snap/share/?.lua;;"

resolutions=25x10,50x20,100x40
backends=dynrelax,fire,lbfgs,ipopt,newton
cases=frozen_up_up,frozen_down_up,unconstrained_down_up
max_time=45
outdir=${BENCH_OUT:-out/bench}
sets="--set resolutions=$resolutions --set backends=$backends --set cases=$cases --set max_time=$max_time --set out=$outdir ${BENCH_SET:-}"
cmd="$lcem run scripts/bench/paper.lua $sets"

load_before=$(cut -d' ' -f1-3 /proc/loadavg)
start=$(date -u '+%Y-%m-%d %H:%M UTC')
t0=$(date +%s)
# shellcheck disable=SC2086
"$snap/lcem" run scripts/bench/paper.lua --quiet $sets --set "lcem=$snap/lcem"
t1=$(date +%s)
load_after=$(cut -d' ' -f1-3 /proc/loadavg)

# the parameters the bench actually used (BENCH_SET may override the defaults)
setting() { sed -n "s/^$1 = //p" "$outdir/settings.txt"; }
res_used=$(setting resolutions)
cases_used=$(setting cases | tr ',' ' ')
backends_used=$(setting backends | tr ',' ' ')
finest=${res_used##*,}
nxf=${finest%x*}
nyf=${finest#*x}

asm=""
if [ -x "$build/tests/bench_assembly" ]; then
  asm=$("$build/tests/bench_assembly" "$nxf" "$nyf" 3 | grep '^|')
fi

mkdir -p docs/img
rm -f docs/img/bench_*.png
plots=share/lcem/plots
imgs=""
for c in $cases_used; do
  png=docs/img/bench_error_time_${c}.png
  gnuplot -e "dir='$outdir'; case='$c'; cells='$finest'; backends='$backends_used'; title='$c, $finest cells: relative energy error against wall time'; out='$png'" "$plots/bench_error_time.gp"
done
gnuplot -e "dir='$outdir'; cases='$cases_used'; out='docs/img/bench_error_h.png'" "$plots/bench_error_h.gp"
gnuplot -e "dir='$outdir'; cases='$cases_used'; backends='$backends_used'; out='docs/img/bench_time_unknowns.png'" "$plots/bench_time_unknowns.gp"

cc_version=$(cc --version | head -n1)
blas=$(dpkg-query -W -f='${Package} ${Version}\n' 'libopenblas0*' 2>/dev/null | tr '\n' ';' | sed 's/;$//; s/;/, /g')
[ -n "$blas" ] || blas="no OpenBLAS package found by dpkg"
cpu=$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //')
mem=$(awk '/MemTotal/ {printf "%.1f GiB", $2 / 1048576}' /proc/meminfo)
rev=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
dirty=$(git status --porcelain --untracked-files=no 2>/dev/null | grep -c . || true)

out=docs/benchmarks.md
tmp=$out.tmp
{
printf 'Regenerate with `bash tools/make_docs_benchmarks.sh` (it runs `%s`); edit the prose in that script, never this file.\n\n' "$cmd"
cat <<'EOF'
# Benchmarks: speed against error

Which backend, which mesh, for which tolerance? Every backend minimises the same discrete
problem from the same initial guess (the two prescribed arcs blended linearly in X1); the
error of a run at time t is the relative distance of its energy from a tightly converged
`newton` solution **on the same mesh**, |E(t) − E_ref| / |E_ref|, read off the history CSV of
the solve. This separates the solver error (this page's first tables) from the
discretisation error (the last table), which does not depend on the backend.

EOF
printf '## Machine\n\n'
printf -- '- CPU: %s, %s logical CPUs (`nproc`), memory %s\n' "$cpu" "$(nproc)" "$mem"
printf -- '- compiler: %s\n' "$cc_version"
printf -- '- BLAS: %s\n' "$blas"
printf -- '- assembly threads: %s (threads = 0 means all %s cores); CHOLMOD/OpenBLAS threads: library default\n' "$(setting threads)" "$(nproc)"
printf -- '- date: %s; the bench took %s s; lcem at git %s (%s tracked files modified in the working tree)\n' "$start" "$((t1 - t0))" "$rev" "$dirty"
printf -- '- load average (1, 5, 15 min): %s before, %s after the run\n\n' "$load_before" "$load_after"
cat <<'EOF'
The machine is shared: with a load average above the number of CPUs the absolute times
are inflated by other processes, and by different amounts from run to run. The ratios
between backends are measured on the same case and mesh within minutes of each other, which
is the most this machine allows; compare ratios, not absolute seconds, across reports.

EOF
cat "$outdir/tables.md"
printf '\n## Error against wall time\n\n'
printf 'Relative energy error against the wall time of the solve on the finest mesh (%s), one plot per case; the dashed lines are 1e-3 and 1e-6. An error of exactly 0 is drawn at 1e-17; the data of every mesh are in `%s/err_<case>_<mesh>_<backend>.dat`.\n\n' "$finest" "$outdir"
for c in $cases_used; do
  printf '![%s, %s](img/bench_error_time_%s.png)\n\n' "$c" "$finest" "$c"
done
printf '## Error against h and time against unknowns\n\n'
printf '![discretisation error against h](img/bench_error_h.png)\n\n'
printf '![time to 1e-6 against unknowns](img/bench_time_unknowns.png)\n\n'
if [ -n "$asm" ]; then
  printf '## Assembly throughput at %s\n\n' "$finest"
  printf 'Quadrature points per second for energy + gradient and for energy + gradient + Hessian on the Down-Up initial guess, 1 and 2 threads, best of 3 (`%s/tests/bench_assembly %s %s 3`, run right after the bench):\n\n' "$build" "$nxf" "$nyf"
  printf '%s\n\n' "$asm"
fi
cat <<'EOF'
## How to read this and what it does not show

- *Reference.* The reference is `newton` stopped at a relative gradient norm of `ref_gtol`.
  On the finer meshes Newton can stop a little above it, at the rounding floor of the
  gradient (status `failed-stalled`, gnorm in the table); its energy is then converged to
  rounding, which is what the error needs. A backend that ends on a *different* local
  minimum shows a final error that levels off instead of falling.
- *Time.* The solve's own clock: the first Newton iteration includes CHOLMOD's symbolic
  analysis; process start-up and the scene's construction are not counted.
- *Memory.* VmHWM of the child process that ran the solve: the whole process (Lua, the
  scene, the backend's buffers and factor), so on small meshes it is dominated by the fixed
  size of the process and the exponents understate the backends' own growth.
- *Exponents* come from at most as many points as meshes ran, with only the runs that
  reached 1e-6; an exponent from two points is a slope, not a fit.
- Not yet here: `plbfgs` and coarse-to-fine continuation (issue 8) and the paper's 400x160
  mesh (`BENCH_SET="--set resolutions=100x40,200x80,400x160 --set max_time=600"`, hours with
  `dynrelax`).
EOF
} > "$tmp"
mv "$tmp" "$out"
echo "make_docs_benchmarks: wrote $out"
