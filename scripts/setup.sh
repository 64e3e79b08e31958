#!/usr/bin/env bash
# Installs what mlmap needs to build and test on Debian 12 (bookworm):
# liboctomap (the OctoMap bridge) and octomap-tools (its interop tests).
# Safe to run again: packages already present are skipped.
set -euo pipefail

APT_PACKAGES=(pkg-config liboctomap-dev octomap-tools)

missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
