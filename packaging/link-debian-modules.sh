#!/usr/bin/env bash
# Make Debian's python3-louis (and python3-brlapi where installed) importable inside the venv,
# without exposing the rest of Debian's dist-packages. PyPI's package named "louis" is unrelated
# and must never be installed.
set -euo pipefail
venv=${1:?usage: link-debian-modules.sh VENV}
site=$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
linkdir="$venv/debian-modules"
mkdir -p "$linkdir"
for dist in /usr/lib/python3/dist-packages; do
  [ -d "$dist/louis" ] && ln -sfn "$dist/louis" "$linkdir/louis"
  for so in "$dist"/brlapi*.so; do
    [ -e "$so" ] && ln -sfn "$so" "$linkdir/$(basename "$so")"
  done
done
echo "$(cd "$linkdir" && pwd)" > "$site/finger-eye-debian-modules.pth"
if "$venv/bin/python" -m pip show louis >/dev/null 2>&1; then
  echo "link-debian-modules: removing PyPI's unrelated 'louis' package" >&2
  "$venv/bin/python" -m pip uninstall -y louis
fi
"$venv/bin/python" -c 'import louis, sys; assert louis.version().startswith("3."), louis.version(); print("liblouis", louis.version())'
