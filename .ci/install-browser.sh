#!/usr/bin/env bash
# Install a headless Chromium for the browser tests (tests/e2e/test_view_browser.py)
# when it is missing. Debian/Ubuntu: the `chromium` package (/usr/bin/chromium).
# Without it the browser tests are skipped with a reason, never failed.
set -euo pipefail

if command -v chromium >/dev/null 2>&1; then
  echo "chromium: $(command -v chromium)"
  exit 0
fi
if ! command -v apt-get >/dev/null 2>&1; then
  echo "install-browser: no apt-get here; install Chromium yourself (the browser tests will be skipped)" >&2
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ] && command -v sudo >/dev/null 2>&1; then SUDO="sudo"; fi
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium
echo "chromium: $(command -v chromium)"
