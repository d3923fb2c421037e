#!/usr/bin/env bash
# tools/make_docs_edgelayer.sh - regenerate the section "What the default
# reading converges to" of docs/discretisation.md (issue 20, point 4) and its
# figures docs/img/edgelayer_*.png.
#
#   bash tools/make_docs_edgelayer.sh [BUILD_DIR]     (default: build)
#
# Runs BUILD_DIR/core/lcem run scripts/study/edge_layer.lua as three solve-only
# parts, at most two side by side (one assembly thread each: the machine has 2
# cores), each writing its measurements to out/edgelayer/records_*.lua, then
# once more to report on all (the markdown block and the plot data), draws the
# figures with gnuplot (share/lcem/plots/edgelayer_profiles.gp) and replaces the block
# between <!-- edgelayer:begin --> and <!-- edgelayer:end --> of
# docs/discretisation.md (inserting it before "## Assembly throughput" if
# absent).  tools/make_docs_discretisation.sh keeps that block when it
# rewrites the rest of the page.  About 30 minutes on a loaded 2-core
# machine with the default meshes.
#
# EDGELAYER_CELLS and EDGELAYER_BENDING_CELLS override the meshes of the
# laplacian and the bending runs (comma-separated, h halving);
# EDGELAYER_SOLVE="a c" solves only those parts and reports on the records
# (and their provenance) the last run left of the others; EDGELAYER_SOLVE=""
# only reports.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
[ -f "$build/build.ninja" ] || meson setup "$build" --buildtype=release
ninja -C "$build" >/dev/null
command -v gnuplot >/dev/null || { echo "make_docs_edgelayer: gnuplot not found (apt-get install gnuplot-nox)" >&2; exit 1; }
lcem=$build/core/lcem
study=scripts/study/edge_layer.lua
outdir=out/edgelayer
# three parts, each one `lcem run` writing out/edgelayer/records_<part>.lua and
# provenance_<part>.txt: a = the laplacian runs, b = bending with strong rows,
# c = bending with the weak penalty.  a and b run side by side, c after a.
# bending runs coarse-to-fine (each mesh from the refined solutions of the
# coarser ones: one equilibrium across the meshes) with newton's trust
# region: solved directly from the blended arcs, 100x40 took 79 line-search
# iterations and did not converge in 1800 s.
cells_a=${EDGELAYER_CELLS:-25x10,50x20,100x40,200x80}
cells_bc=${EDGELAYER_BENDING_CELLS:-25x10,50x20,100x40,200x80}
mkdir -p "$outdir"
declare -A runs=([a]=laplacian:strong,laplacian:weak [b]=bending:strong [c]=bending:weak)
declare -A cells=([a]=$cells_a [b]=$cells_bc [c]=$cells_bc)
declare -A extra=([a]="" [b]="--set nested=true --set method=trust-region" [c]="--set nested=true --set method=trust-region")
rev=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
dirty=$(git status --porcelain 2>/dev/null | grep -c . || true)
declare -A pid
start_part() {
  local p=$1
  rm -f "$outdir/records_$p.lua" "$outdir/provenance_$p.txt"
  (
    load_before=$(cut -d' ' -f1-3 /proc/loadavg)
    t0=$(date +%s)
    # shellcheck disable=SC2086
    "$lcem" run "$study" --quiet --set "cells=${cells[$p]}" --set "runs=${runs[$p]}" ${extra[$p]} \
      --set "record=$outdir/records_$p.lua" 2> "$outdir/solve_$p.log"
    printf 'runs %s on %s%s: lcem at git %s (%s files modified or untracked), solved %s in %d s wall time; load average %s before, %s after\n' \
      "${runs[$p]}" "${cells[$p]}" "${extra[$p]:+ (}${extra[$p]}${extra[$p]:+)}" "$rev" "$dirty" "$(date -u '+%Y-%m-%d %H:%M UTC')" "$(($(date +%s) - t0))" \
      "$load_before" "$(cut -d' ' -f1-3 /proc/loadavg)" > "$outdir/provenance_$p.txt"
  ) &
  pid[$p]=$!
}
finish_part() {
  wait "${pid[$1]}" || {
    echo "make_docs_edgelayer: part $1 (${runs[$1]}) of $study failed:" >&2
    tail -20 "$outdir/solve_$1.log" >&2
    exit 1
  }
}
# EDGELAYER_SOLVE: the parts to solve again (default all; empty: none); the
# others are reported from their last records
solve=${EDGELAYER_SOLVE-a b c}
case " $solve " in *" a "*) start_part a ;; esac
case " $solve " in *" b "*) start_part b ;; esac
case " $solve " in *" a "*) finish_part a ;; esac
case " $solve " in *" c "*) start_part c ;; esac
case " $solve " in *" b "*) finish_part b ;; esac
case " $solve " in *" c "*) finish_part c ;; esac
# the parts with records; a part without them (never solved here, or stopped
# before its end) is named in the page as missing
records="" missing=""
for p in a b c; do
  if [ -f "$outdir/records_$p.lua" ] && [ -f "$outdir/provenance_$p.txt" ]; then
    records="$records${records:+,}$outdir/records_$p.lua"
  else
    missing="$missing $p"
  fi
done
[ -n "$records" ] || { echo "make_docs_edgelayer: no records in $outdir (solve: EDGELAYER_SOLVE='a b c')" >&2; exit 1; }
rm -f "$outdir"/*.dat "$outdir"/meshes_*.txt
report=$("$lcem" run "$study" --quiet --set "report=$records" --set "out=$outdir")
# the meshes of a run, as the report found them in the records
meshes_of() { cat "$outdir/meshes_$1.txt"; }
plot() { # name kind edge ycol xcol runs ylabel xlabel xmax title (no apostrophes: gnuplot quotes)
  local vars="" i=0 r
  for r in $6; do i=$((i + 1)); vars="$vars meshes$i='$(meshes_of "$r")';"; done
  gnuplot -e "dir='$outdir'; out='docs/img/edgelayer_$1.png'; kind='$2'; edge='$3'; ycol=$4; xcol=$5; runs='$6';$vars ylab='$7'; xlab='$8'; xmax=$9; ttl='${10}'" \
    share/lcem/plots/edgelayer_profiles.gp
}
# the runs among $1 that the report wrote data of kind $2 for
present() {
  local r out=""
  for r in $1; do compgen -G "$outdir/$2_${r}_*.dat" >/dev/null && out="$out $r"; done
  printf '%s' "${out# }"
}
all=$(present "laplacian-strong laplacian-weak bending-strong bending-weak" profile)
plot free profile free 3 1 "$all" "energy density (J/m^2)" "distance d from the free edge (mm)" 1 \
  "energy density of the second-derivative term across the free edges (mean over the middle half of X1)"
plot arc profile left 3 1 "$all" "energy density (J/m^2)" "distance d from the left arc (mm)" 0.5 \
  "energy density of the second-derivative term across the left (positioned) arc (mean over the middle half of X2)"
plot excess excess left 4 2 "$(present "laplacian-strong bending-strong" excess)" "strong minus weak (J/m^2)" "d / h" 8 \
  "excess density of the strong rows over the weak penalty across the left arc, against the distance in cells"

block=$(mktemp)
trap 'rm -f "$block"' EXIT
{
cat <<'EOF'
<!-- edgelayer:begin -->
## What the default reading converges to

In the default reading of the paper's Down-Up case (top and bottom edges free, the arcs
positioned and imposed as constraint rows, `unconstrained` director, nematic reference)
the Laplacian energy keeps falling as h halves (`docs/benchmarks.md`, section C). Two
explanations predict different things. If the continuum problem had no smooth minimiser
at a free edge (|Δx|² vanishes on every harmonic map, so nothing controls the second
derivatives up to a free edge), the minimiser would build a layer along the free edges
whose width is set by the mesh, and the energy in it would not settle. If it is a
discretisation error, the layer sits where the discrete problem differs from the
continuum one, and it goes away when that difference is removed. The study below
measures both edges: the profiles of the term's energy density across the free edges and
across the arcs, on every mesh, and the width of each layer against h; it repeats the
measurements with the arcs imposed weakly (`impose = "weak"`, the penalty of "Four
prescribed edges" above, which leaves the natural boundary condition to the energy), and
with the Koiter-type `bending` term (`docs/bending.md`) in place of the Laplacian. The
energies are non-convex: a solve on each mesh from the blended arcs may reach another
equilibrium than the solve on its neighbours (with `bending` the direct and the coarse-to-fine
solves of one mesh can end at different energies), and a layer compared across meshes must be one equilibrium's. The bending runs
therefore go coarse-to-fine (`nested`: each mesh from the exact refinement of the coarser
meshes' solutions, `levels` = its place in the list) with Newton's trust region; the
energy table gives each solve's lambda_min and index from the second-order check. The
laplacian runs are direct solves from the blended arcs. Other meshes: `EDGELAYER_CELLS`,
`EDGELAYER_BENDING_CELLS`.

EOF
printf 'Generated by `bash tools/make_docs_edgelayer.sh`: it runs `%s run %s` in three solve-only parts, then reports on their records. Every number below is printed by the study.\n\n' \
  "$lcem" "$study"
for p in a b c; do
  if [ -f "$outdir/provenance_$p.txt" ] && [ -f "$outdir/records_$p.lua" ]; then
    printf -- '- %s\n' "$(cat "$outdir/provenance_$p.txt")"
  else
    printf -- '- runs %s: no records (not solved, or stopped before the end of its last mesh); not reported below\n' "${runs[$p]}"
  fi
done
printf '\n'
printf '%s\n' "$report"
cat <<'EOF'

The figures draw the profiles the tables measure; each panel is one run, each curve one
mesh. The term's energy density across the free edges:

![energy density across the free edges](img/edgelayer_free.png)

Across the left arc:

![energy density across the left arc](img/edgelayer_arc.png)

The strong rows' excess over the weak penalty on the same mesh across the left arc,
against the distance from the arc in cells (d/h). If the curves of all meshes fall on one
another, the excess is a layer whose width the mesh sets:

![the strong rows' excess density across the left arc](img/edgelayer_excess.png)

**How to read it.** The tables say, from the measured slopes, which layers have a fixed
width and which are set by the mesh, and which strips carry the change of the energy from
mesh to mesh; the energies of the weak runs say whether the energy settles once the arcs
no longer impose the rows' extra condition. `lcem run scripts/down_up.lua` prints a line
naming this section whenever it reports the energy of a reading measured here not to be
mesh-converged.
<!-- edgelayer:end -->
EOF
} > "$block"

out=docs/discretisation.md
python3 - "$out" "$block" <<'PY'
import sys, re
path, block = sys.argv[1], open(sys.argv[2]).read()
text = open(path).read()
m = re.search(r"<!-- edgelayer:begin -->.*?<!-- edgelayer:end -->\n?", text, re.S)
if m:
    text = text[:m.start()] + block + text[m.end():]
else:
    at = text.find("## Assembly throughput")
    text = text[:at] + block + "\n" + text[at:] if at >= 0 else text.rstrip("\n") + "\n\n" + block
open(path + ".tmp", "w").write(text)
PY
mv "$out.tmp" "$out"
echo "make_docs_edgelayer: wrote the edge-layer section of $out and docs/img/edgelayer_*.png"
