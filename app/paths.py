"""Where Finger-Eye keeps its data and logs: FINGEREYE_HOME or --home, else the platform's dirs."""

from __future__ import annotations

import os
from pathlib import Path

import platformdirs

APP_NAME = "finger-eye"
_override: Path | None = None


def set_home(path: str | os.PathLike[str] | None) -> None:
    """Use one folder for everything (the --home option)."""
    global _override
    _override = Path(path).expanduser() if path else None


def home() -> Path | None:
    if _override is not None:
        return _override
    env = os.environ.get("FINGEREYE_HOME")
    return Path(env).expanduser() if env else None


def _ensure(path: Path) -> Path:
    path.mkdir(parents=True, exist_ok=True, mode=0o700)
    return path


def data_dir() -> Path:
    base = home()
    return _ensure(base / "data" if base else Path(platformdirs.user_data_dir(APP_NAME)))


def log_dir() -> Path:
    base = home()
    return _ensure(base / "logs" if base else Path(platformdirs.user_log_dir(APP_NAME)))


def database_path() -> Path:
    return data_dir() / "fingereye.sqlite3"


def runtime_dir() -> Path:
    """Sockets of running services (the glove service): FINGEREYE_RUNTIME_DIR, else
    <home>/run with FINGEREYE_HOME or --home, else $XDG_RUNTIME_DIR/finger-eye, else
    /tmp/finger-eye-UID."""
    env = os.environ.get("FINGEREYE_RUNTIME_DIR")
    if env:
        return _ensure(Path(env))
    base = home()
    if base:
        return _ensure(base / "run")
    xdg = os.environ.get("XDG_RUNTIME_DIR")
    return _ensure(Path(xdg) / APP_NAME if xdg else Path(f"/tmp/{APP_NAME}-{os.getuid()}"))


def pin_key_path() -> Path:
    """The device-held key that peppers the clinician PIN's hash: FINGEREYE_PIN_KEY, else
    <home>/device/pin.key with FINGEREYE_HOME or --home (tests, development), else
    /var/lib/finger-eye/pin.key (created by the installer, outside every reader's home)."""
    env = os.environ.get("FINGEREYE_PIN_KEY")
    if env:
        return Path(env)
    base = home()
    if base:
        return base / "device" / "pin.key"
    return Path("/var/lib") / APP_NAME / "pin.key"
