#!/usr/bin/env bash
# Install the Debian packages the study needs; does nothing when all are there.
# Uses sudo when not root. All project Python runs on Debian's /usr/bin/python3,
# the interpreter YADE is built against.
set -euo pipefail
PKGS=(yade python3-numpy python3-pandas python3-statsmodels python3-scipy python3-matplotlib python3-pytest-xdist
      python3-meshio python3-pytest python3-distributed)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "install_deps: installing ${missing[*]}"
SUDO=(); [ "$(id -u)" -ne 0 ] && SUDO=(sudo)
"${SUDO[@]}" apt-get update -q
"${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${missing[@]}"
