#!/usr/bin/env bash
# The test command: installs what is missing, then runs the whole test suite.
# pytest exits 5 when it collects nothing; that is passed on as a failure. The 15 slowest tests are
# listed at the end (where the CI time goes).
cd "${0%/*}" || exit 1
./install_deps.sh || exit 1
exec .venv/bin/python3 -m pytest -q -p no:cacheprovider -n "$(nproc)" --durations=15 tests "$@"
