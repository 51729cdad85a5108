#!/usr/bin/env bash
# Debian packages the test suite needs beyond Python (root + apt only).
# Idempotent: installs only what is missing; `apt-get update` runs once when needed.
set -euo pipefail
PKGS=(
)
missing=()
for p in "${PKGS[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
    echo "installing Debian packages: ${missing[*]}" >&2
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
