#!/usr/bin/env bash
# Remove the results of one profile (default: all) so ./run_all.sh starts over.
cd "${0%/*}" || exit 1
root="${STUDY_RESULTS:-results}"
if [ $# -eq 0 ]; then
  find "$root" -mindepth 1 -maxdepth 1 -type d -exec rm -rf {} +
else
  for p in "$@"; do rm -rf "${root:?}/$p"; done
fi
