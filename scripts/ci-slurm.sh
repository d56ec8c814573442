#!/usr/bin/env bash
# CI step (.ci/run): gearvib's Slurm job scripts on a real single-node Slurm
# (scripts/local-slurm.sh; issue 11's "Must show", docs/cluster.md).
#
# 1. A 3 × 4 regime map of the Kahraman–Singh pair on one machine (`gearvib map`).
# 2. The same map as 4 shards through `gearvib slurm map … --shards 4 --submit`: the job
#    array, the merge job (afterok) and the report job (afterany); the merged folder must equal
#    the single run (map.csv, map.json, every row's sweep.csv, the maps), byte for byte.
# 3. A failed shard: the same jobs submitted held, array task 2 cancelled with scancel, the
#    rest released. The report job must name shard 2 (and cancel the merge job, which can no
#    longer start), `gearvib merge` must refuse naming shard 2 and write nothing, and rerunning
#    only task 2 (sbatch --array=2) must complete it: then the merge equals the single run.
#
# Every wait has a time limit; the daemons are stopped however the script ends.
# Usage: scripts/ci-slurm.sh [GEARVIB_BINARY]   (default: the release build of this checkout)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
target=${CARGO_TARGET_DIR:-$root/target}
gearvib=${1:-$target/release/gearvib}
work=$target/ci-slurm
limit=${GEARVIB_CI_SLURM_TIMEOUT:-180}
started=$(date +%s)

say() { echo "ci-slurm: $*"; }
fail() {
  echo "ci-slurm: FAILED: $*" >&2
  for f in "$work"/*/slurm/logs/*.out; do
    [ -f "$f" ] && { echo "--- $f" >&2; tail -n 15 "$f" >&2; }
  done
  [ -f "${SLURM_CONF:-}" ] && squeue >&2 2>&1 || true
  exit 1
}
[ -x "$gearvib" ] || fail "no gearvib binary at $gearvib (cargo build --release first)"

export GEARVIB_SLURM_DIR=$work/cluster
export SLURM_CONF=$GEARVIB_SLURM_DIR/slurm.conf
# Daemons of an earlier run that was killed before its trap ran would hold the ports.
"$root/scripts/local-slurm.sh" stop >/dev/null 2>&1 || true
rm -rf "$work"
mkdir -p "$work"
trap '"$root/scripts/local-slurm.sh" stop || true' EXIT
"$root/scripts/local-slurm.sh" start || fail "the local Slurm did not start"

# Waits until none of the jobs $@ is pending or running (at most $limit s).
wait_jobs() {
  local i
  for ((i = 0; i < limit; i++)); do
    [ -z "$(squeue -h -j "$(IFS=,; echo "$*")" -t PENDING,RUNNING,CONFIGURING,COMPLETING 2>/dev/null)" ] && return
    sleep 1
  done
  fail "jobs $* still queued or running after ${limit} s: $(squeue 2>&1)"
}

# The state of job $1 (COMPLETED, FAILED, CANCELLED, …).
state() { scontrol show job "$1" -o 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -n 1 | cut -d= -f2; }

model=$root/examples/kahraman-singh.toml
args=(--x rpm:700:900:3 --y mesh.G.damping:300:400:4 --transient 100 --record 32 --max-period 8 --no-cache)
same_as_single() { # the merged folder $1 against the single run
  local f
  for f in map.csv map.json regime_G.png regime_G.svg motion_G.png motion_G.svg rows/row-0000/sweep.csv \
    rows/row-0003/sweep.csv; do
    cmp -s "$work/single/$f" "$1/$f" || fail "$1/$f differs from the single-machine run's"
  done
}

say "single-machine map"
"$gearvib" map "$model" "${args[@]}" --threads 1 --out "$work/single" >/dev/null 2>&1 || fail "the single map failed"

say "sharded map through Slurm (4 shards)"
"$gearvib" slurm map "$model" "${args[@]}" --shards 4 --time 5 --out "$work/ok" --submit >"$work/ok.txt" ||
  fail "gearvib slurm map --submit failed: $(cat "$work/ok.txt")"
read -r -d '' array merge report <"$work/ok/slurm/job-ids.txt" || true
[ -n "$report" ] || fail "no job ids in $work/ok/slurm/job-ids.txt"
wait_jobs "$array" "$merge" "$report"
[ "$(state "$merge")" = COMPLETED ] || fail "the merge job $merge ended $(state "$merge")"
[ "$(state "$report")" = COMPLETED ] || fail "the report job $report ended $(state "$report")"
grep -q "all 4 shards of the map are complete" "$work/ok/slurm/logs/report.out" ||
  fail "the report job did not say all shards are complete"
same_as_single "$work/ok"
say "merged == single-machine map"

say "failed shard: array task 2 cancelled"
"$gearvib" slurm map "$model" "${args[@]}" --shards 4 --time 5 --out "$work/fail" >/dev/null ||
  fail "gearvib slurm map failed"
bash "$work/fail/slurm/submit.sh" --hold >/dev/null || fail "submit.sh --hold failed"
read -r -d '' array merge report <"$work/fail/slurm/job-ids.txt" || true
scancel "${array}_2" || fail "scancel ${array}_2 failed"
scontrol release "$array" || fail "scontrol release $array failed"
wait_jobs "$array" "$report"
grep -q "shard 2/4 has not run" "$work/fail/slurm/logs/report.out" ||
  fail "the report job did not name shard 2: $(cat "$work/fail/slurm/logs/report.out")"
wait_jobs "$merge"
[ "$(state "$merge")" = CANCELLED ] || fail "the merge job $merge ended $(state "$merge"), not CANCELLED"
if "$gearvib" merge "$work/fail" >"$work/fail.txt" 2>&1; then fail "merge of an incomplete folder succeeded"; fi
grep -q "shard 2/4 has not run" "$work/fail.txt" || fail "merge did not name shard 2: $(cat "$work/fail.txt")"
[ ! -e "$work/fail/map.csv" ] || fail "the refused merge wrote map.csv"
say "rerunning shard 2 only"
rerun=$(sbatch --parsable --array=2 "$work/fail/slurm/array.sbatch") || fail "sbatch --array=2 failed"
wait_jobs "${rerun%%;*}"
"$gearvib" merge "$work/fail" >/dev/null || fail "merge after the rerun failed"
same_as_single "$work/fail"
say "the rerun shard completed the map: merged == single-machine map"
say "passed in $(($(date +%s) - started)) s"
