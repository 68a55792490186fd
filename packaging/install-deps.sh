#!/usr/bin/env bash
# Install the Debian packages Finger-Eye needs, only those missing, non-interactively.
# Works on Debian 12 (bookworm) and 64-bit Raspberry Pi OS (bookworm), as root or through sudo.
set -euo pipefail

REQUIRED=(
  python3 python3-venv python3-dev
  tesseract-ocr tesseract-ocr-eng
  espeak-ng libespeak-ng1
  liblouis20 liblouis-data python3-louis
  libportaudio2 alsa-utils sox
  i2c-tools
  tmux
  # The study server's tests start a throw-away PostgreSQL (initdb + pg_ctl); a device only
  # needs the client side, which psycopg's wheel brings. Debian's package starts a cluster of
  # its own: `systemctl disable --now postgresql` on a Pi that is not a study server.
  postgresql
)
OPTIONAL=(brltty python3-brlapi)

missing=()
for pkg in "${REQUIRED[@]}" "${OPTIONAL[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$pkg")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all Debian packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then
    SUDO="sudo"
  else
    echo "install-deps: need root or sudo to install: ${missing[*]}" >&2
    exit 3
  fi
fi

export DEBIAN_FRONTEND=noninteractive
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -qq
# Required packages must install; optional ones (BRLTTY) are tried separately so a
# missing optional package never blocks set-up.
req_missing=()
opt_missing=()
for pkg in "${missing[@]}"; do
  if [[ " ${OPTIONAL[*]} " == *" $pkg "* ]]; then opt_missing+=("$pkg"); else req_missing+=("$pkg"); fi
done
if [ ${#req_missing[@]} -gt 0 ]; then
  $SUDO apt-get install -y -qq --no-install-recommends "${req_missing[@]}"
fi
if [ ${#opt_missing[@]} -gt 0 ]; then
  # brltty's postinst must not start a daemon that grabs serial ports during set-up.
  $SUDO apt-get install -y -qq --no-install-recommends "${opt_missing[@]}" \
    || echo "install-deps: optional packages not installed: ${opt_missing[*]}" >&2
fi
echo "install-deps: done"
