#!/usr/bin/env bash
# Installs those of the given Debian packages that are not installed (apt-get,
# through sudo when not root); sourced or run: scripts/install_missing.sh PKG...
install_missing() {
  local missing=() p sudo=""
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -gt 0 ] || return 0
  echo "installing ${missing[*]}" >&2
  [ "$(id -u)" -ne 0 ] && sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}
if [ "${BASH_SOURCE[0]}" = "$0" ]; then
  set -euo pipefail
  install_missing "$@"
fi
