#!/usr/bin/env bash
# Install the Debian packages Finger-Eye needs, only those missing, non-interactively.
# Works on Debian 12 (bookworm) and 64-bit Raspberry Pi OS (bookworm), as root or through sudo.
set -euo pipefail

# Reading languages: English always; more from --languages de,fr,... or from
# packaging/languages.conf (one code a line, '#' comments). Each language brings its Tesseract
# data; the fonts are for the rendered test pages of other scripts (Cyrillic, Devanagari).
# The codes and packages are the rows of profiles/languages.py (a test keeps them in step).
declare -A TESSERACT=(
  [en]=eng [de]=deu [fr]=fra [es]=spa [pt]=por [nl]=nld [pl]=pol [cs]=ces [da]=dan [no]=nor
  [ru]=rus [hi]=hin
)
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
LANGUAGES_CONF="${FINGEREYE_LANGUAGES_CONF:-$HERE/languages.conf}"
languages=()
list_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    --list) list_only=1; shift ;;
    --languages) IFS=',' read -r -a languages <<< "${2:-}"; shift 2 ;;
    --languages=*) IFS=',' read -r -a languages <<< "${1#--languages=}"; shift ;;
    -h|--help) echo "usage: install-deps.sh [--languages en,de,fr,...] [--list]"; exit 0 ;;
    *) echo "install-deps: unknown option $1 (usage: --languages en,de,fr,... [--list])" >&2; exit 2 ;;
  esac
done
if [ ${#languages[@]} -eq 0 ] && [ -f "$LANGUAGES_CONF" ]; then
  mapfile -t languages < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "$LANGUAGES_CONF" | grep -v '^$')
fi
LANGUAGE_PACKAGES=()
for code in "${languages[@]}"; do
  code="${code,,}"
  [ -z "$code" ] && continue
  if [ -z "${TESSERACT[$code]:-}" ]; then
    echo "install-deps: unknown language '$code' (known: ${!TESSERACT[*]})" >&2
    exit 2
  fi
  [ "$code" = en ] || LANGUAGE_PACKAGES+=("tesseract-ocr-${TESSERACT[$code]}")
done
if [ ${#LANGUAGE_PACKAGES[@]} -gt 0 ]; then
  LANGUAGE_PACKAGES+=(fonts-dejavu-core fonts-noto-core)
fi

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
  "${LANGUAGE_PACKAGES[@]}"
)
OPTIONAL=(brltty python3-brlapi)
if [ "$list_only" -eq 1 ]; then  # the packages this configuration needs, one a line
  printf '%s\n' "${REQUIRED[@]}" "${OPTIONAL[@]}"
  exit 0
fi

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
