#!/usr/bin/env bash
# Reproduce the paper's computations: the main job (the Down-Up scenario at
# the paper's resolution, everything in out/) and the interpretation study
# (docs/paper.md and docs/img/paper_*.png, scripts/study/paper_study.lua).
# Usage: bash tools/make_docs_paper.sh [RESOLUTIONS]   (default 24x10,48x20)
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
res=${1:-24x10,48x20}
mkdir -p out
build/core/lcem run scripts/down_up.lua --json out/down_up.json
build/core/lcem run scripts/study/paper_study.lua --set resolutions="$res" --set dynrelax_cells=24x10 --set dynrelax_time=60 --quiet
