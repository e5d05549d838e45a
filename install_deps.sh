#!/usr/bin/env bash
# Install the Debian packages the study needs, then SALib (not in Debian) into the virtual
# environment .venv beside this file; does nothing when all are there.
# Uses sudo when not root. All project Python runs on Debian's /usr/bin/python3,
# the interpreter YADE is built against; .venv sees Debian's packages (--system-site-packages)
# and adds only SALib, installed without dependencies so no Debian package is shadowed.
set -euo pipefail
PKGS=(yade python3-numpy python3-pandas python3-statsmodels python3-scipy python3-matplotlib python3-pytest-xdist
      python3-meshio python3-pytest python3-distributed python3-sklearn python3-venv python3-multiprocess
      python3-mypy liggghts time)
SALIB=1.4.8  # last SALib for pandas < 2 (Debian bookworm: numpy 1.24, scipy 1.10, pandas 1.5)
VENV="$(dirname "$0")/.venv"
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "install_deps: installing ${missing[*]}"
  SUDO=(); [ "$(id -u)" -ne 0 ] && SUDO=(sudo)
  "${SUDO[@]}" apt-get update -q
  "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${missing[@]}"
fi
[ -x "$VENV/bin/python" ] || /usr/bin/python3 -m venv --system-site-packages "$VENV"
"$VENV/bin/python" -c "import importlib.metadata as m; assert m.version('SALib') == '$SALIB'" 2>/dev/null && exit 0
echo "install_deps: installing SALib $SALIB into $VENV"
"$VENV/bin/python" -m pip install -q --disable-pip-version-check --no-deps "SALib==$SALIB"
