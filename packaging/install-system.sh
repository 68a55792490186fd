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

# The glove service (its own process, real-time heartbeat) as a system unit for this user.
user=$(id -un)
data=$("$target/venv/bin/python" -c 'from app import paths; print(paths.data_dir())')
$SUDO install -d -m 0755 /etc/finger-eye
printf 'FINGEREYE_PYTHON=%s\nFINGEREYE_GLOVE_BUS=1\nFINGEREYE_DB=%s\nFINGEREYE_CALIBRATIONS=%s\n' \
  "$target/venv/bin/python" "$data/fingereye.sqlite3" "$data/glove" \
  | $SUDO tee "/etc/finger-eye/glove-$user.env" >/dev/null
$SUDO install -m 0644 "$here/packaging/udev/61-finger-eye-glove.rules" /etc/udev/rules.d/
$SUDO install -m 0644 "$here/packaging/systemd/finger-eye-glove@.service" /etc/systemd/system/
$SUDO systemctl daemon-reload 2>/dev/null || true
$SUDO systemctl enable "finger-eye-glove@$user.service" 2>/dev/null || true

# The clinician PIN is set once, now, by whoever installs the device (it also creates the
# device-held key that peppers its hash); afterwards it changes only with the current PIN.
# Provisioning scripts: FINGEREYE_PIN=123456 bash packaging/install-system.sh
# The key lives outside the reader's home (so a copy of the home or the database lacks it).
$SUDO install -d -m 0700 -o "$user" /var/lib/finger-eye
if [ -n "${FINGEREYE_PIN:-}" ]; then
  printf '%s\n' "$FINGEREYE_PIN" | "$target/venv/bin/fingereye" sessions pin --pin-stdin
else
  echo "Set the clinician PIN (6 digits or more) now:"
  "$target/venv/bin/fingereye" sessions pin
fi

mkdir -p "$HOME/.config/systemd/user"
install -m 0644 "$here/packaging/systemd/finger-eye.service" "$HOME/.config/systemd/user/"
# The study sync (not enabled: a study sets up its server first, see docs/study.md).
install -m 0644 "$here/packaging/systemd/finger-eye-sync.service" \
  "$here/packaging/systemd/finger-eye-sync.timer" "$HOME/.config/systemd/user/"
echo "Installed. Check with: $target/venv/bin/fingereye doctor"
echo "Start reading at login with: systemctl --user enable --now finger-eye"
