#!/usr/bin/env bash
# Regenerate docs/paper.md and docs/img/paper_*.png: the interpretation
# study of the paper's section 4 (scripts/study/paper_study.lua).
# Usage: bash tools/make_docs_paper.sh [RESOLUTIONS]   (default 50x20,100x40)
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
res=${1:-50x20,100x40}
build/core/lcem run scripts/study/paper_study.lua --set resolutions="$res" --quiet
