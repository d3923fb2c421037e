#!/bin/sh
# tools/make_docs_benchmarks.sh - regenerate docs/benchmarks.md and docs/img/bench_*.png
# (issues 8 and 9: speed against error, cost growth, discretisation error).
#
#   bash tools/make_docs_benchmarks.sh [BUILD_DIR]        (or: ninja -C BUILD_DIR bench-report)
#
# One command for the whole report.  It runs
# `BUILD_DIR/core/lcem run scripts/bench/paper.lua` with that script's defaults
# (sections A, B, C: about 70 minutes on an idle 2-core machine with the
# default `newton` references; see the top of scripts/bench/paper.lua), then
# BUILD_DIR/tests/bench_assembly on the finest mesh run (section A's mesh if A
# ran) for the assembly throughput at 1 and 2 threads, and draws the plots with
# gnuplot as the bench lists them in its plots.txt.  Options go to the bench
# with BENCH_SET, e.g. a quick check:
#
#   BENCH_SET="--set sections=B,C --set resolutions=12x5,24x10 --set max_time=5
#              --set disc_resolutions=12x5,24x10,48x20" bash tools/make_docs_benchmarks.sh
#
# or the faster references once they exist: BENCH_SET="--set ref_backend=plbfgs
# --set ref_levels=3".  The output directory is BENCH_OUT (default out/bench).
# Everything in docs/benchmarks.md except the prose comes from that run; the
# prose is in this script and in scripts/bench/paper.lua.
set -eu
build=${1:-build}
cd "$(dirname "$0")/.."
build=${build#"$PWD"/} # as the report names it: relative to the checkout when inside it
lcem=$build/core/lcem
[ -x "$lcem" ] || { echo "make_docs_benchmarks: $lcem not built (ninja -C $build)" >&2; exit 1; }
command -v gnuplot >/dev/null || { echo "make_docs_benchmarks: gnuplot not found (apt-get install gnuplot-nox)" >&2; exit 1; }

# Run from a snapshot of the executable, the plugins and the Lua modules
# (tools/snapshot.sh says why).
. tools/snapshot.sh
lcem_snapshot "$lcem" "$build" bench

outdir=${BENCH_OUT:-out/bench}
sets="--set out=$outdir ${BENCH_SET:-}"
cmd="$lcem run scripts/bench/paper.lua $sets"

# the code that ran: taken before the run, whose own outputs (docs/benchmarks.md,
# docs/img/bench_*.png) are tracked files that it rewrites
rev=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
dirty=$(git status --porcelain --untracked-files=no 2>/dev/null | grep -c . || true)
load_before=$(cut -d' ' -f1-3 /proc/loadavg)
start=$(date -u '+%Y-%m-%d %H:%M UTC')
t0=$(date +%s)
# shellcheck disable=SC2086
"$snap/lcem" run scripts/bench/paper.lua --quiet $sets --set "lcem=$snap/lcem"
t1=$(date +%s)
load_after=$(cut -d' ' -f1-3 /proc/loadavg)

# the parameters the bench actually used (BENCH_SET may override the defaults)
setting() { sed -n "s/^$1 = //p" "$outdir/settings.txt"; }
sections=$(setting sections)
last() { echo "$1" | tr ',' '\n' | grep . | tail -n1; }
case ",$sections," in
  *,A,*) acells=$(setting paper_cells) ;;
  *,B,*) acells=$(last "$(setting resolutions)") ;;
  *) acells=$(last "$(setting disc_resolutions)") ;;
esac
nxa=${acells%x*}
nya=${acells#*x}

asm=""
if [ -x "$build/tests/bench_assembly" ]; then
  asm=$(LCEM_PLUGIN_PATH="$snap/plugins" "$build/tests/bench_assembly" "$nxa" "$nya" 3 | grep '^|')
fi

mkdir -p docs/img
rm -f docs/img/bench_*.png
# plots.txt: script <TAB> gnuplot variables <TAB> PNG name, one plot a line
tab=$(printf '\t')
while IFS="$tab" read -r gp vars png; do
  gnuplot -e "dir='$outdir'; out='docs/img/$png'; $vars" "share/lcem/plots/$gp.gp"
done < "$outdir/plots.txt"

cc_version=$(cc --version | head -n1)
# installed variants only (dpkg-query also lists the known, uninstalled ones)
blas=$(dpkg-query -W -f='${db:Status-Abbrev} ${Package} ${Version}\n' 'libopenblas0*' 2>/dev/null |
       awk '$1 == "ii" { printf "%s%s %s", sep, $2, $3; sep = ", " }')
[ -n "$blas" ] || blas="no OpenBLAS package found by dpkg"
cpu=$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //')
mem=$(awk '/MemTotal/ {printf "%.1f GiB", $2 / 1048576}' /proc/meminfo)

out=docs/benchmarks.md
tmp=$out.tmp
{
printf 'Regenerate with `bash tools/make_docs_benchmarks.sh` (it runs `%s`, then `%s/tests/bench_assembly %s %s 3` and gnuplot); edit the prose in that script and in scripts/bench/paper.lua, never this file.\n\n' "$cmd" "$build" "$nxa" "$nya"
cat <<'EOF'
# Benchmarks: speed against error

Which backend, which mesh, for which tolerance? Every backend minimises the same discrete
problem from the same initial guess (the two prescribed arcs blended linearly in X1); the
error of a run at time t is the relative distance of its energy from a tightly converged
reference solution **on the same mesh**, |E(t) − E_ref| / |E_ref|, read off the history CSV
of the solve. This separates the solver error (sections A and B) from the discretisation
error (section C), which does not depend on the backend. Section A is the paper's
resolution on the unconstrained Down-Up case (issue 8: `newton` and `plbfgs`, with and
without coarse-to-fine continuation, and every backend's peak memory); section B every
backend on the three cases on coarser meshes, with the growth of the cost with the number
of unknowns; section C the energies on meshes halving h, their observed order and a
Richardson-extrapolated continuum value.
Which backend the main job (the README's first command) uses by default is measured
on the main job itself, each candidate with its second-order check, in `docs/main_job.md`
(`bash tools/make_docs_main_job.sh`).

EOF
printf '## Machine\n\n'
printf -- '- CPU: %s, %s logical CPUs (`nproc`), memory %s\n' "$cpu" "$(nproc)" "$mem"
printf -- '- compiler: %s\n' "$cc_version"
printf -- '- BLAS: %s\n' "$blas"
printf -- '- assembly threads: %s (threads = 0 means all %s cores)\n' "$(setting threads)" "$(nproc)"
printf -- '- OpenBLAS threads (CHOLMOD supernodal factorisations of newton and ipopt): %s; plbfgs sets 1 for its solve (its `blas_threads` option, default 1: its three small scalar factors run faster on one)\n' \
  "${OPENBLAS_NUM_THREADS:+OPENBLAS_NUM_THREADS=$OPENBLAS_NUM_THREADS}${OPENBLAS_NUM_THREADS:-library default (OPENBLAS_NUM_THREADS unset: one per CPU)}"
printf -- '- date: %s; the bench took %s s; lcem at git %s (%s tracked files modified in the working tree)\n' "$start" "$((t1 - t0))" "$rev" "$dirty"
printf -- '- load average (1, 5, 15 min): %s before, %s after the run\n\n' "$load_before" "$load_after"
cat <<'EOF'
The machine is shared: with a load average above the number of CPUs the absolute times
are inflated by other processes, and by different amounts from run to run. The ratios
between backends are measured on the same case and mesh within minutes of each other, which
is the most this machine allows; compare ratios, not absolute seconds, across reports.

EOF
cat "$outdir/report.md"
if [ -n "$asm" ]; then
  printf '\n## Assembly throughput at %s\n\n' "$acells"
  printf 'Quadrature points per second for energy + gradient and for energy + gradient + Hessian on the Down-Up initial guess, 1 and 2 threads, best of 3 (`%s/tests/bench_assembly %s %s 3`, run right after the bench):\n\n' "$build" "$nxa" "$nya"
  printf '%s\n' "$asm"
fi
cat <<'EOF'

## How to read this and what it does not show

- *Reference.* The reference backend (`ref_backend`, with `ref_levels`) is stopped at a
  relative gradient norm that grows like h^-4 with the mesh (the gradient's rounding floor
  does). If it stops at that floor first (status `converged-rounding`: the host measured the
  gradient's floor there) its energy is converged to rounding, which is what the error needs; the table
  gives its gnorm. A backend that ends on a *different* local minimum shows a final error
  that levels off instead of falling.
- *Time.* The solve's own clock: the first Newton iteration includes CHOLMOD's symbolic
  analysis; process start-up and the scene's construction are not counted. A run
  `backend@N` (N levels of coarse-to-fine continuation) includes the coarse levels: its
  history covers the final level, shifted by their total wall time.
- *Memory.* VmHWM of the child process that ran the solve: the whole process (Lua, the
  scene, the backend's buffers and factor), so on small meshes it is dominated by the fixed
  size of the process and the exponents understate the backends' own growth. A capped run
  gives the peak up to the cap.
- *Exponents* come from at most as many points as meshes ran, with only the runs that
  reached the error; an exponent from two points is a slope, not a fit. Where a finer run
  hit its wall-time cap first, the table adds the lower bound that run measures on the
  slope from the finest mesh that reached the error; the explicit and gradient backends
  (dynrelax, fire, lbfgs) need of order (L/h)^2 iterations, so expect their exponents
  near 2 against about 1 for the backends that use the Hessian.
EOF
# the section "Non-convex energies" belongs to tools/make_docs_nonconvex.sh:
# kept as it is
if [ -f "$out" ] && grep -q '<!-- nonconvex:begin -->' "$out"; then
  printf '\n'
  sed -n '/<!-- nonconvex:begin -->/,/<!-- nonconvex:end -->/p' "$out"
fi
} > "$tmp"
mv "$tmp" "$out"
echo "make_docs_benchmarks: wrote $out"
