#!/bin/sh
# tools/make_docs_main_job.sh - regenerate docs/main_job.md: which backend the
# main job (scripts/down_up.lua, the README's first command) uses by default,
# by measurement on the main job itself (issue 16, point 2).
#
#   bash tools/make_docs_main_job.sh [BUILD_DIR]
#
# It runs `BUILD_DIR/core/lcem run scripts/bench/main_job.lua` (the main job's
# problem once per candidate backend, each with its second-order check) and
# adds the machine and its load.  The four default candidates at 400x160 took
# 1356 s in all at load average 9-14 (each second-order check, one CHOLMOD
# factorisation and block Lanczos, 40-95 s of it); on an idle machine plan
# about half that.  Options
# go to the bench with MAIN_JOB_SET, e.g. a quick check on a coarse mesh:
#
#   MAIN_JOB_SET="--set cells=40x16" bash tools/make_docs_main_job.sh
#
# The output directory is MAIN_JOB_OUT (default out/main_job).  Everything in
# docs/main_job.md except the prose comes from that run; the prose is in this
# script and in scripts/bench/main_job.lua.
set -eu
build=${1:-build}
cd "$(dirname "$0")/.."
build=${build#"$PWD"/}
lcem=$build/core/lcem
[ -x "$lcem" ] || { echo "make_docs_main_job: $lcem not built (ninja -C $build)" >&2; exit 1; }

# a snapshot of the executable, plugins and Lua modules (tools/snapshot.sh)
. tools/snapshot.sh
lcem_snapshot "$lcem" "$build" main_job

outdir=${MAIN_JOB_OUT:-out/main_job}
sets="--set out=$outdir ${MAIN_JOB_SET:-}"
cmd="$lcem run scripts/bench/main_job.lua $sets"
rev=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
dirty=$(git status --porcelain --untracked-files=no 2>/dev/null | grep -c . || true)
load_before=$(cut -d' ' -f1-3 /proc/loadavg)
start=$(date -u '+%Y-%m-%d %H:%M UTC')
t0=$(date +%s)
# shellcheck disable=SC2086
"$snap/lcem" run scripts/bench/main_job.lua --quiet $sets
t1=$(date +%s)
load_after=$(cut -d' ' -f1-3 /proc/loadavg)
cpu=$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //')

out=docs/main_job.md
tmp=$out.tmp
{
printf 'Regenerate with `bash tools/make_docs_main_job.sh` (it runs `%s`); edit the prose in that script and in scripts/bench/main_job.lua, never this file.\n\n' "$cmd"
cat <<'EOT'
# The main job's default backend

The README's first command, `lcem run scripts/down_up.lua`, solves the paper's
unconstrained Down-Up case at the paper's resolution. Its backend (the `backend` and
`backend_options` parameters, defaults in `M.defaults` of share/lcem/paper.lua) should be
the fastest one that is robust on that problem: measured here on the problem itself, not
inferred from coarser meshes (docs/benchmarks.md has those, and every backend).

EOT
printf '## Machine\n\n'
printf -- '- CPU: %s, %s logical CPUs (`nproc`); the runs took %s s in all\n' "$cpu" "$(nproc)" "$((t1 - t0))"
printf -- '- date: %s; lcem at git %s (%s tracked files modified in the working tree)\n' "$start" "$rev" "$dirty"
printf -- '- load average (1, 5, 15 min): %s before, %s after the runs\n\n' "$load_before" "$load_after"
cat <<'EOT'
The machine is shared: a load average above the number of CPUs inflates the wall times,
by different amounts from run to run. The iteration, evaluation and Hessian counts do not
depend on the load.

EOT
cat "$outdir/main_job.md"
} > "$tmp"
mv "$tmp" "$out"
echo "make_docs_main_job: wrote $out"
