#!/usr/bin/env bash
# The whole study for one profile, from a shell:
#   design -> run -> collect -> analyze -> validate -> report
# Usage: ./run_all.sh [--profile smoke|quick|paper] [--backend local|dask] [--jobs N]
# Each step logs to results/<profile>/logs/<step>.log and is skipped when it
# already finished with the same config (sha256 of config/study.toml); the
# runs themselves are skipped one by one when finished. ./clean.sh starts over.
cd "${0%/*}" || exit 1
set -o pipefail
profile=quick
run_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --profile) profile="$2"; shift 2 ;;
    --backend|--jobs|--scheduler) run_args+=("$1" "$2"); shift 2 ;;
    -h|--help) sed -n '2,8p' "$0"; exit 0 ;;
    *) echo "run_all.sh: unknown option '$1' (allowed: --profile, --backend, --jobs, --scheduler)" >&2; exit 2 ;;
  esac
done
./install_deps.sh || exit 1
PY=/usr/bin/python3
./study check-config --profile "$profile" || exit 2
hash=$($PY -c 'import sys; sys.path.insert(0, "."); from core import config; print(config.load()["_hash"])') || exit 2
root="${STUDY_RESULTS:-results}/$profile"
logs="$root/logs"
mkdir -p "$logs"

step() {  # step NAME COMMAND...: run once per config, log to its own file
  local name=$1; shift
  local marker="$logs/$name.done"
  if [ -f "$marker" ] && [ "$(cat "$marker")" = "$hash" ]; then
    echo "== $name: done already (skipped)"; return 0
  fi
  echo "== $name: $* (log: $logs/$name.log)"
  local t0=$SECONDS
  if "$@" 2>&1 | tee "$logs/$name.log"; then
    echo "$hash" > "$marker"
    echo "== $name: finished in $((SECONDS - t0)) s"
  else
    echo "== $name: FAILED after $((SECONDS - t0)) s; see $logs/$name.log" >&2
    exit 1
  fi
}

step design   ./study design   --profile "$profile"
step run      ./study run      --profile "$profile" "${run_args[@]}"
step collect  ./study collect  --profile "$profile"
step analyze  ./study analyze  --profile "$profile"
step validate ./study validate --profile "$profile"
step report   ./study report   --profile "$profile"
echo "Report: $root/report/index.html (summary: $root/report/summary.json)"
