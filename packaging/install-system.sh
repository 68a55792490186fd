#!/usr/bin/env bash
# Install Finger-Eye for a user on a Raspberry Pi (64-bit Raspberry Pi OS bookworm) or Debian 12:
# Debian packages, a virtualenv under ~/.local/share/finger-eye, udev rules for the glove's I2C
# bus, cameras and serial ports, and the user service. Run from a checkout as the user who reads
# (sudo is used for the system parts).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
target=${FINGEREYE_PREFIX:-$HOME/.local/share/finger-eye}
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo

bash "$here/packaging/install-deps.sh"
/usr/bin/python3 -m venv "$target/venv"
bash "$here/packaging/link-debian-modules.sh" "$target/venv"
"$target/venv/bin/python" -m pip install --quiet --upgrade "pip>=23"
"$target/venv/bin/python" -m pip install --quiet "$here"

$SUDO groupadd -f fingereye
$SUDO usermod -a -G fingereye,audio,video,i2c "$(id -un)" 2>/dev/null \
  || $SUDO usermod -a -G fingereye,audio,video "$(id -un)"
$SUDO install -m 0644 "$here/packaging/udev/60-finger-eye.rules" /etc/udev/rules.d/
$SUDO udevadm control --reload-rules 2>/dev/null || true

mkdir -p "$HOME/.config/systemd/user"
install -m 0644 "$here/packaging/systemd/finger-eye.service" "$HOME/.config/systemd/user/"
# The study sync (not enabled: a study sets up its server first, see docs/study.md).
install -m 0644 "$here/packaging/systemd/finger-eye-sync.service" \
  "$here/packaging/systemd/finger-eye-sync.timer" "$HOME/.config/systemd/user/"
echo "Installed. Check with: $target/venv/bin/fingereye doctor"
echo "Start reading at login with: systemctl --user enable --now finger-eye"
