"""Profiles as TOML files: read with the standard library's tomllib, written here.

The file holds one profile, the user's settings under ``[profile]`` and the clinician's ceilings
under ``[ceilings]``, so that a clinician reading the file sees at once which numbers are theirs::

    format = 1

    [profile]
    name = "alice"
    output_mode = "both"
    ...

    [ceilings]
    max_intensity_ma = 4.0
    max_session_minutes = 30
"""

from __future__ import annotations

import json
import os
import stat
import tomllib
from pathlib import Path
from typing import Any

from drivers.files import InputFileError, read_regular, shown
from profiles.errors import BadProfileFile, InvalidSetting
from profiles.model import CEILINGS, SETTINGS, Profile

FORMAT = 1
MAX_FILE_BYTES = 1_000_000  # a profile is under 2 kB; nothing a person writes is near this


def dumps(profile: Profile) -> str:
    """The TOML text of one profile."""
    data = profile.as_dict()
    lines = [
        "# Finger-Eye profile. Ceilings are set by a clinician and cannot be raised by the user.",
        f"format = {FORMAT}",
        "",
        "[profile]",
    ]
    for key in ("name", *SETTINGS):
        if key in CEILINGS:
            continue
        lines.append(f"{key} = {_value(data[key])}")
    lines += ["", "[ceilings]"]
    lines += [f"{key} = {_value(data[key])}" for key in CEILINGS]
    return "\n".join(lines) + "\n"


def loads(text: str) -> Profile:
    """A profile from TOML text; raises :class:`BadProfileFile` or :class:`InvalidSetting`."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise BadProfileFile(f"not valid TOML: {exc}") from exc
    except RecursionError:  # tomllib recurses once per nested table or array
        raise BadProfileFile("not a profile: nested deeper than Python can read") from None
    version = doc.get("format", FORMAT)
    if version != FORMAT:
        raise BadProfileFile(f"profile file format {version!r} is not one this program reads")
    section = doc.get("profile")
    if not isinstance(section, dict):
        raise BadProfileFile("no [profile] table in the file")
    ceilings = doc.get("ceilings", {})
    if not isinstance(ceilings, dict):
        raise BadProfileFile("[ceilings] must be a table")
    misplaced = sorted(set(section) & set(CEILINGS))
    if misplaced:
        raise BadProfileFile(f"{misplaced[0]} belongs under [ceilings], not [profile]")
    unknown = sorted(set(ceilings) - set(CEILINGS))
    if unknown:
        raise BadProfileFile(f"{unknown[0]} is not a ceiling; known: {', '.join(CEILINGS)}")
    data: dict[str, Any] = {**section, **ceilings}
    if isinstance(data.get("electrode_gains"), list):
        data["electrode_gains"] = tuple(data["electrode_gains"])
    try:
        return Profile.from_dict(data)
    except TypeError as exc:  # a value of a type the dataclass cannot take at all
        raise InvalidSetting(str(exc)) from exc


def write(profile: Profile, path: str | os.PathLike[str]) -> None:
    """Write atomically: a crash leaves the old file or the new one, never half of one."""
    target = Path(path)
    _check_target(target)
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_NOFOLLOW, 0o600)
        os.fchmod(fd, 0o600)  # a profile holds a person's settings: theirs alone, any umask
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(dumps(profile))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise BadProfileFile(f"cannot write {shown(target)}: {exc.strerror or exc}") from exc


def _check_target(target: Path) -> None:
    try:
        st = os.lstat(target)
    except FileNotFoundError:
        return
    except OSError as exc:
        raise BadProfileFile(f"cannot write {shown(target)}: {exc.strerror or exc}") from exc
    if not stat.S_ISREG(st.st_mode):
        raise BadProfileFile(f"{shown(target)} is not a regular file: it is not replaced")


def read(path: str | os.PathLike[str]) -> Profile:
    """A profile from a TOML file (a regular file of at most :data:`MAX_FILE_BYTES`)."""
    try:
        data = read_regular(path, "profile file", MAX_FILE_BYTES)
    except InputFileError as exc:
        raise BadProfileFile(str(exc)) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise BadProfileFile(f"{shown(path)} is not UTF-8 text") from None
    return loads(text)


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)  # shortest round-tripping form; always has a '.' or an exponent
    if isinstance(value, str):
        # JSON's escapes (\" \\ \n \t \uXXXX) are all valid in a TOML basic string
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")
