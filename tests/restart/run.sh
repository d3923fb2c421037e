#!/bin/bash
# tests/restart/run.sh LCEM - interrupt a run that writes checkpoints, restart
# it from the last checkpoint, and check it reaches the uninterrupted answer.
set -u
lcem=$(realpath "$1")
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
args=(run "$here/scenario.lua" --set backend=dynrelax --set cells=40x16 --set gtol=1e-9 --quiet)
"$lcem" "${args[@]}" --json ref.json > ref.out 2>&1 || { cat ref.out; echo "FAIL: reference run"; exit 1; }
# interrupted run with checkpoints every 0.1 s
"$lcem" "${args[@]}" --checkpoint-every 0.1 --checkpoint ck.bin > int.out 2>&1 &
pid=$!
for _ in $(seq 1 100); do [ -s ck.bin ] && break; sleep 0.05; done
sleep 0.3
kill -INT "$pid"
wait "$pid"
code=$?
[ -s ck.bin ] || { cat int.out; echo "FAIL: no checkpoint written"; exit 1; }
ls .ck.bin.tmp.* >/dev/null 2>&1 && { echo "FAIL: a temporary checkpoint file was left behind"; exit 1; }
echo "interrupted run exited $code"
"$lcem" "${args[@]}" --restart ck.bin --json rst.json > rst.out 2>&1 || { cat rst.out; echo "FAIL: restart run"; exit 1; }
# the restart run is --quiet: the JSON shows the stage and its iterations
python3 - ref.json rst.json <<'PY' || exit 1
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
ea, eb = a["solves"][-1]["energy"]["total"], b["solves"][-1]["energy"]["total"]
ia, ib = a["solves"][-1]["iterations"], b["solves"][-1]["iterations"]
rel = abs(ea - eb) / abs(ea)
print(f"reference {ea:.17g} J in {ia} iterations; restarted {eb:.17g} J in {ib} iterations; rel. diff {rel:.2e}")
if rel > 1e-8: sys.exit("FAIL: the restarted run did not reach the same energy")
if not ib < ia: sys.exit("FAIL: the restarted stage did not start from the checkpoint")
PY
echo "1 passed, 0 failed"
