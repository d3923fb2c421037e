#!/bin/sh
# tools/make_docs_multigrid.sh - regenerate docs/multigrid.md (issue 21: the
# multigrid preconditioner, matrix-free against assembled Hessian products,
# the backends that use it against those that do not).
#
#   bash tools/make_docs_multigrid.sh [BUILD_DIR]
#
# One command for the whole page.  It runs, one after the other:
#   1. BUILD_DIR/tests/bench_mg on MG_CELLS for the hierarchy, the cycle's
#      convergence factor and its cost (variants MG_VARIANTS);
#   2. BUILD_DIR/tests/bench_hessfree on MG_CELLS: assembled against
#      matrix-free Hessian products;
#   3. BUILD_DIR/core/lcem run scripts/bench/multigrid.lua, once per entry of
#      MG_STAGES (each in its own process, so that its peak memory is its own):
#      "cells|runs" pairs separated by spaces; every run is limited to
#      MG_MAX_TIME s (default 300).
# The defaults run every backend at 100x40, the three plbfgs variants (the
# factor, the multigrid cycle, the multigrid cycle with the nested start) and
# newtonkrylov:hessian=matfree at 200x80, the plbfgs variants at 400x160 and
# the two multigrid ones at 800x320: an estimated 20-30 minutes on an idle
# 2-core machine (not measured: the machine was shared when this was
# written), much longer on a loaded one (the page prints the load average of every part; MG_CELLS, MG_VARIANTS,
# MG_STAGES and MG_MAX_TIME choose less, and the page names what ran).  Every
# figure of docs/multigrid.md comes from this run; the prose is in this script
# and in the benches' headers.
set -eu
build=${1:-build}
cd "$(dirname "$0")/.."
build=${build#"$PWD"/}
lcem=$build/core/lcem
for x in "$lcem" "$build/tests/bench_mg" "$build/tests/bench_hessfree"; do
  [ -x "$x" ] || { echo "make_docs_multigrid: $x not built (ninja -C $build)" >&2; exit 1; }
done

cells=${MG_CELLS:-100x40,200x80,400x160}
variants=${MG_VARIANTS:-flags:scalar;flags:psd;flags:scalar,coarse:redisc;flags:scalar,smoother:sgs,degree:2}
all=plbfgs,plbfgs:precond=mg,newtonkrylov,newtonkrylov:hessian=psd,newtonkrylov:hessian=matfree,newton,petsc
# the nested start: plbfgs:precond=mg on cells/4, cells/2 to coarse_gtol first
nested=plbfgs:precond=mg:levels=3:coarse_gtol=1e-3
maxt=${MG_MAX_TIME:-300}
fast=plbfgs,plbfgs:precond=mg,$nested
stages=${MG_STAGES:-"100x40|$all,$nested 200x80|$fast,newtonkrylov:hessian=matfree 400x160|$fast 800x320|plbfgs:precond=mg,$nested"}

# run from a snapshot of the executables and plugins: a rebuild of the tree
# during the run must not swap a binary under it
snap=$(mktemp -d "${TMPDIR:-/tmp}/lcem_mgdoc.XXXXXX")
trap 'rm -rf "$snap"' EXIT
mkdir -p "$snap/plugins" "$snap/share"
cp "$lcem" "$snap/lcem"
cp "$build/tests/bench_mg" "$build/tests/bench_hessfree" "$snap/"
cp "$build"/plugins/lcem_*.so "$snap/plugins/"
cp -r share/lcem "$snap/share/"
export LCEM_PLUGIN_PATH="$snap/plugins"
export LUA_PATH="$snap/share/?.lua;;"

rev=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
dirty=$(git status --porcelain --untracked-files=no 2>/dev/null | grep -c . || true)
start=$(date -u '+%Y-%m-%d %H:%M UTC')
t0=$(date +%s)
load() { cut -d' ' -f1-3 /proc/loadavg; }

l0=$(load)
mg=$("$snap/bench_mg" "cells=$cells" "variants=$variants")
l1=$(load)
hf=$("$snap/bench_hessfree" "cells=$cells")
l2=$(load)
runs=""
for st in $stages; do
  c=${st%%|*}
  r=${st#*|}
  part=$("$snap/lcem" run scripts/bench/multigrid.lua --quiet --set "cells=$c" --set "runs=$r" --set "max_time=$maxt" \
    --set "points=$snap/points.txt")
  runs="$runs
\`$lcem run scripts/bench/multigrid.lua --quiet --set cells=$c --set runs=$r --set max_time=$maxt\`:

$part
"
done
fit=$("$snap/lcem" run scripts/bench/multigrid.lua --quiet --set fit_only=true --set "points=$snap/points.txt")
[ -n "$fit" ] || fit="No run reached 1e-6 on two meshes."
l3=$(load)
t1=$(date +%s)

cpu=$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //')
mem=$(awk '/MemTotal/ {printf "%.1f GiB", $2 / 1048576}' /proc/meminfo)
out=docs/multigrid.md
tmp=$out.tmp
{
printf 'Regenerate with `bash tools/make_docs_multigrid.sh` (it runs `%s/tests/bench_mg cells=%s variants=%s`, `%s/tests/bench_hessfree cells=%s` and `%s run scripts/bench/multigrid.lua` once per stage of `%s`); edit the prose in that script, never this file.\n\n' \
  "$build" "$cells" "$variants" "$build" "$cells" "$lcem" "$stages"
cat <<'EOF'
# Multigrid: the preconditioner, the Hessian it needs, and the backends that use it

The box-spline basis refines exactly by subdivision, so the grid hierarchy (the scene on
cells / 2, / 4, ...) and the prolongation between consecutive levels are exact and free;
`core/mg` builds a V-cycle on them (Galerkin or rediscretised coarse operators, Chebyshev
or block Gauss-Seidel smoothers on nodal and edge-strip blocks, CHOLMOD on the coarsest
level). `plbfgs` uses one cycle as its initial inverse Hessian (`precond=mg`) instead of
its fine factorisation; `newtonkrylov` is a trust-region Newton whose Steihaug-Toint CG is
preconditioned by it. The nested start (`plbfgs:precond=mg:levels=3:coarse_gtol=1e-3`:
scene:solve's coarse-to-fine continuation) solves the same problem first on cells / 4 and
cells / 2 to a loose tolerance and prolongs each result exactly (the box-spline
subdivision) as the next mesh's start; the coarse solves count in its times. All runs are
the paper's unconstrained Down-Up case from its initial guess.

EOF
printf '## Machine and run\n\n'
printf -- '- CPU: %s, %s logical CPUs, memory %s\n' "$cpu" "$(nproc)" "$mem"
printf -- '- date: %s; the whole page took %s s; lcem at git %s (%s tracked files modified)\n' "$start" "$((t1 - t0))" "$rev" "$dirty"
printf -- '- load average (1, 5, 15 min): %s before the multigrid table, %s before the Hessian table, %s before the backends, %s at the end\n\n' "$l0" "$l1" "$l2" "$l3"
cat <<'EOF'
**The machine is shared** (2 cores, several other jobs at once): a load average above 2
means the wall times below are inflated by other processes, by different amounts from
minute to minute. The figures that do not depend on the load are the counts (cycle
convergence factors, PCG iterations, evaluations, Hessians, CG iterations) and, nearly, the
CPU times and the ratios to one gradient measured in the same minute (columns "gradient
equivalents"); compare those, not absolute seconds, with other reports.

## 1. The cycle

`tests/bench_mg`: per variant and mesh, the levels, the fine coordinates where the
boundary projection changed a refined coarse correction, the cost of one cycle in products
with the fine operator, the convergence factor of the stationary iteration x <- x + M (b - A x)
on the level-0 operator (geometric mean of the A-norm error reduction, iterations 6..20, from
a random error: mesh independence means this column does not grow with the mesh), the
preconditioned CG iterations to 1e-8, and the set-up and one cycle in gradients.

EOF
printf '%s\n\n' "$mg"
cat <<'EOF'
## 2. Is assembling the Hessian needed? Matrix-free against assembled products

`tests/bench_hessfree`, at the initial guess: the reduced Hessian models assembled (in
gradients: each includes its gradient), the scalar reference operator through the 3 x 3
path (36 x 36 element matrices, the same-coordinate entries kept) and through the nodal
path (12 x 12 element matrices on the nodal pattern), one product with the assembled exact
Hessian (the upper CSC on one thread, as `hess_apply` does it, and the symmetric CSR on the
thread team, as the cycle does), and the matrix-free product by a difference of gradients
(one gradient forward, two central) with its error against the assembled product. The last
column is the break-even (t_H - t_g) / (t_fd - t_prod): the number of products one Hessian
must serve before assembling it is cheaper than computing each product matrix-free.

EOF
printf '%s\n\n' "$hf"
cat <<'EOF'
How to read it against section 3: `newtonkrylov` makes one exact-Hessian set-up per Newton
iteration and CG iterations / Newton iterations products with it (section 3's columns), and
builds its multigrid on a second model (PSD); `newtonkrylov:hessian=psd` takes its products
from the PSD model the cycle is built on, one assembly per iteration instead of two;
where that quotient is above the break-even the assembled Hessian is the cheaper way to
its products, and the difference products are also inexact (their error column bounds how
tightly CG can solve with them). The multigrid itself needs its level-0 operator's entries
in any case: the smoother's nodal and strip blocks are factored from them and the Galerkin
coarse operators are P^T A P of them, so a matrix-free cycle would still assemble the
block diagonal and would have to use rediscretised coarse operators (compare their factor in
section 1). The nodal path makes the scalar reference operator (the cycle's cheapest model)
at a fraction of the 3 x 3 path's cost and with a ninth of its entries per coordinate pair.

## 3. Backends: speed against error

`scripts/bench/multigrid.lua`: per mesh, the time of one gradient (an `lbfgs` probe), then
each backend from the same initial guess to gtol; the error of a run at time t is
|E(t) - E_ref| / |E_ref| against the lowest converged final energy on the same mesh. Energies
in J (= N m); times run from the call's start: the problem's set-up, the backend's
set-ups (factorisations, the hierarchy) and a nested start's coarse levels included;
evaluations are energy + gradient evaluations (the final level's, with the coarse
levels' given apart), Hessians are Hessian-model assemblies (for `newtonkrylov` both its
product model and its preconditioner's).

The time of one gradient t_g is measured by the solve's own clock around each
energy + gradient evaluation (scene:solve's `timing.gradient_time / timing.gradients`),
not the backend's vector work, set-ups or the second-order check after the run; a run's
"gradient equivalents" divide its time to 1e-6 by the t_g of that same run (its final
level's gradients, measured in the same minutes as the run, which on a shared machine
matters most). Under each table, where each run's time went: the host services timed
around their calls (count / s), the backend's own work (the rest of its run), the checks
after it, one gradient in ms and one multigrid cycle in gradients.

Issue 21's targets, to hold against the line "Fastest to 1e-6" under each table and the
growth table at the end: 400 x 160 to 1e-6 in <= 5 s wall, set-up included, and <= 80
gradient equivalents; 800 x 320 in <= 30 s; 1600 x 640 (3.1 M unknowns) in <= 120 s and
<= 8 GB; the time growing no faster than N^1.1. A mesh or backend missing below was not run
(the stages of this run are named at the top of the page; every stage is kept under about
10 minutes on the shared machine).
EOF
printf '%s\n' "$runs"
printf '### Growth over all stages\n\n%s\n' "$fit"
} > "$tmp"
mv "$tmp" "$out"
echo "make_docs_multigrid: wrote $out"
