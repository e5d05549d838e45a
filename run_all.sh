#!/usr/bin/env bash
# The whole study for one profile, from a shell; the profile's calibration says which chain:
#   sequential (smoke, quick): calibrate (rounds, then the set check) -> collect -> analyze -> validate -> report
#   lhs (paper):               design -> run -> collect -> analyze -> validate -> report
# A profile with a budget (quick) first times the budget's reference run on this machine (./study reference-run,
# a few minutes): the report scales the wall time by it (postproc/budget.py).
# Usage: ./run_all.sh [--profile smoke|quick|paper] [--backend local|dask] [--jobs N]
# Each step logs to results/<profile>/logs/<step>.log, and logs/wall.log keeps the wall time of
# every invocation up to its last step ended (the report's cost; a SIGKILLed step is not in it). Every step is run each time and decides itself what is
# current: calibrate, run and validate skip the runs that finished with the physics of the
# current config, the others take seconds. Ctrl-C stops the runs in flight (exit 130); the next
# ./run_all.sh continues from there. ./clean.sh starts over.
cd "${0%/*}" || exit 1
set -o pipefail
profile=quick
run_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --profile) profile="$2"; shift 2 ;;
    --backend|--jobs|--scheduler) run_args+=("$1" "$2"); shift 2 ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    *) echo "run_all.sh: unknown option '$1' (allowed: --profile, --backend, --jobs, --scheduler)" >&2; exit 2 ;;
  esac
done
./install_deps.sh || exit 1
./study check-config --profile "$profile" || exit 2
steps=$(./study check-config --profile "$profile" --chain) || exit 2
logs="${STUDY_RESULTS:-results}/$profile/logs"
mkdir -p "$logs"
invocation="$(date +%s)-$$"
mark() { echo "$invocation $(date +%s) $1" >> "$logs/wall.log"; }   # wall.log: invocation, epoch s, event
mark start

step() {  # step NAME COMMAND...: run it, log to its own file (tee -i keeps the last lines on Ctrl-C)
  local name=$1; shift
  echo "== $name: $* (log: $logs/$name.log)"
  local t0=$SECONDS rc=0
  "$@" 2>&1 | tee -i "$logs/$name.log" || rc=$?
  [ $rc -eq 0 ] || mark "$name-exit$rc"
  if [ $rc -eq 130 ]; then
    echo "== $name: interrupted after $((SECONDS - t0)) s; ./run_all.sh continues from here" >&2
    exit 130
  elif [ $rc -ne 0 ]; then
    echo "== $name: FAILED (exit $rc) after $((SECONDS - t0)) s; see $logs/$name.log" >&2
    exit 1
  fi
  mark "$name"
  echo "== $name: finished in $((SECONDS - t0)) s"
}

for name in $steps; do
  case "$name" in
    run|calibrate) step "$name" ./study "$name" --profile "$profile" "${run_args[@]}" ;;
    *)             step "$name" ./study "$name" --profile "$profile" ;;
  esac
done
echo "Report: ${STUDY_RESULTS:-results}/$profile/report/index.html (summary: ${STUDY_RESULTS:-results}/$profile/report/summary.json)"
