#!/usr/bin/env bash
# Real-browser check of a report: installs Debian's Chromium and the pinned
# playwright-core driver if they are missing (never a browser of the driver's
# own), unless CHROMIUM_PATH names a browser already installed, then opens the
# report headless and keeps a screenshot.
# Usage: tests/browser/run.sh REPORT.html SCREENSHOT.png
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
report=$1
shot=$2
# CHROMIUM_PATH names another installed Chromium or Chrome (check.mjs uses it).
if [ -n "${CHROMIUM_PATH:-}" ]; then
  [ -x "$CHROMIUM_PATH" ] || { echo "CHROMIUM_PATH=$CHROMIUM_PATH is not an executable" >&2; exit 1; }
elif [ ! -x /usr/bin/chromium ]; then
  echo "installing chromium (Debian package)" >&2
  if [ "$(id -u)" = 0 ]; then sudo=""; else sudo="sudo"; fi
  # apt-get, waiting up to 5 minutes in all for a lock another apt holds (on
  # a fresh machine the system's own upgrades may run at boot); any other
  # failure stops at once with apt-get's message.
  apt() {
    local start=$SECONDS err
    while :; do
      if err=$(DEBIAN_FRONTEND=noninteractive $sudo apt-get -o DPkg::Lock::Timeout=60 "$@" 2>&1 >/dev/null); then
        return 0
      fi
      case "$err" in
        *"Could not get lock"*|*"Unable to lock"*)
          if (( SECONDS - start < 300 )); then sleep 5; continue; fi ;;
      esac
      echo "$err" >&2
      return 1
    done
  }
  apt update -qq
  apt install -y -qq chromium
fi
if ! command -v node >/dev/null; then
  echo "browser check needs node (Node.js 20+)" >&2
  exit 1
fi
if [ ! -d "$here/node_modules/playwright-core" ]; then
  (cd "$here" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --silent --no-audit --no-fund)
fi
mkdir -p "$(dirname "$shot")"
node "$here/check.mjs" "$report" "$shot"
