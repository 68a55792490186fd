"""`fingereye profiles list|show|create|set|delete|export|import`: the users of this device."""

from __future__ import annotations

import argparse
import sys

from app import paths
from app.errors import BadInput, ExitCode, UsageError
from app.output import emit_json, say
from profiles import toml_io
from profiles.model import CEILINGS, SETTINGS, Profile, describe, parse_value
from profiles.store import ProfileStore, Role


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("profiles", help="list, show, create, change, delete, export, import")
    inner: argparse._SubParsersAction[argparse.ArgumentParser] = p.add_subparsers(
        dest="action", metavar="ACTION", parser_class=type(p)
    )

    def add(name: str, help_text: str) -> argparse.ArgumentParser:
        q = inner.add_parser(name, help=help_text, description=help_text)
        q.add_argument("--json", action="store_true", help="print one JSON document")
        return q

    add("list", "the profiles on this device").set_defaults(handler=run_list)
    q = add("show", "every setting of one profile")
    q.add_argument("name")
    q.set_defaults(handler=run_show)
    q = add("create", "a new profile with the default settings, changed by SETTING=VALUE")
    q.add_argument("name")
    q.add_argument("settings", nargs="*", metavar="SETTING=VALUE")
    q.set_defaults(handler=run_create)
    q = add("set", "change settings of a profile (clinician ceilings cannot be raised here)")
    q.add_argument("name")
    q.add_argument("settings", nargs="+", metavar="SETTING=VALUE")
    q.set_defaults(handler=run_set)
    q = add("delete", "delete a profile (its change history is kept)")
    q.add_argument("name")
    q.add_argument("--yes", action="store_true", help="do not ask for confirmation")
    q.add_argument(
        "--pin-stdin", action="store_true",
        help="read the clinician PIN from stdin (a profile with clinician settings needs it)",
    )  # fmt: skip
    q.set_defaults(handler=run_delete)
    q = add(
        "device-ceiling",
        "show or set (clinician PIN) the device's default clinician ceiling: a new profile's,"
        " and the glove's without a profile",
    )
    q.add_argument("ceiling_ma", nargs="?", type=float, metavar="MA")
    q.add_argument("--pin-stdin", action="store_true", help="read the clinician PIN from stdin")
    q.set_defaults(handler=run_device_ceiling)
    q = add("export", "write a profile as TOML to FILE (or to standard output)")
    q.add_argument("name")
    q.add_argument("file", nargs="?")
    q.set_defaults(handler=run_export)
    q = add("import", "create or replace a profile from a TOML file")
    q.add_argument("file")
    q.add_argument("--replace", action="store_true", help="replace a profile of the same name")
    q.set_defaults(handler=run_import)

    def no_action(_args: argparse.Namespace) -> int:
        p.print_help(sys.stderr)
        return ExitCode.USAGE

    p.set_defaults(handler=no_action)
    p.epilog = "settings: " + ", ".join(SETTINGS)


def open_store() -> ProfileStore:
    """The device's profile store, at the database path (honours --home and FINGEREYE_HOME)."""
    return ProfileStore.open(paths.database_path())


def parse_assignments(items: list[str]) -> dict[str, object]:
    changes: dict[str, object] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip().replace("-", "_")
        if not sep or not key:
            raise UsageError(f"{item!r} is not SETTING=VALUE (settings: {', '.join(SETTINGS)})")
        changes[key] = parse_value(key, value)
    return changes


def run_list(args: argparse.Namespace) -> ExitCode:
    with open_store() as store:
        profiles = store.profiles()
        active = store.active_name()
    if args.json:
        emit_json({"active": active, "profiles": [p.as_dict() for p in profiles]})
    elif not profiles:
        say("No profiles yet. Create one with: fingereye profiles create NAME")
    else:
        for p in profiles:
            mark = " (active)" if active and p.name.lower() == active.lower() else ""
            say(f"{p.name}{mark}: {p.output_mode}, grade {p.braille_grade} {p.braille_code},"
                f" {describe('intensity_ma', p.intensity_ma)}")  # fmt: skip
    return ExitCode.OK


def _print_profile(profile: Profile) -> None:
    say(f"Profile {profile.name}")
    for key in SETTINGS:
        mark = " (clinician ceiling)" if key in CEILINGS else ""
        say(f"  {key}: {describe(key, getattr(profile, key))}{mark}")


def run_show(args: argparse.Namespace) -> ExitCode:
    with open_store() as store:
        profile = store.get(args.name)
    if args.json:
        emit_json({"profile": profile.as_dict()})
    else:
        _print_profile(profile)
    return ExitCode.OK


def run_create(args: argparse.Namespace) -> ExitCode:
    changes = parse_assignments(args.settings)
    with open_store() as store:
        # a new profile starts at the device's clinician defaults
        profile = store.new_profile(args.name).replace(**changes)
        store.create(profile)
        if store.active_name() is None:
            store.set_active(profile.name)
    if args.json:
        emit_json({"created": profile.as_dict()})
    else:
        say(f"Created profile {profile.name}.")
    return ExitCode.OK


def run_set(args: argparse.Namespace) -> ExitCode:
    changes = parse_assignments(args.settings)
    with open_store() as store:
        before = store.get(args.name)
        after = store.update(args.name, changes)
    changed = {k: getattr(after, k) for k in changes if getattr(before, k) != getattr(after, k)}
    if args.json:
        emit_json({"profile": after.as_dict(), "changed": _jsonable(changed)})
    else:
        for key, value in changed.items():
            say(f"{after.name}: {describe(key, value)}")
        if not changed:
            say(f"{after.name}: nothing changed")
    return ExitCode.OK


def run_delete(args: argparse.Namespace) -> ExitCode:
    with open_store() as store:
        profile = store.get(args.name)
        if not args.yes:
            if not sys.stdin.isatty():
                raise UsageError(f"add --yes to delete profile {profile.name}")
            sys.stderr.write(f"Delete profile {profile.name}? Type yes to confirm: ")
            sys.stderr.flush()
            if sys.stdin.readline().strip().lower() not in ("y", "yes"):
                say("Kept.")
                return ExitCode.OK
        role = Role.USER
        if store.has_clinician_settings(profile.name):
            _verify_clinician(args)
            role = Role.CLINICIAN
        store.delete(profile.name, role)
    if args.json:
        emit_json({"deleted": profile.name})
    else:
        say(f"Deleted profile {profile.name}.")
    return ExitCode.OK


def run_export(args: argparse.Namespace) -> ExitCode:
    with open_store() as store:
        profile = store.get(args.name)
    if args.file and args.file != "-":
        toml_io.write(profile, args.file)
        if args.json:
            emit_json({"exported": profile.name, "file": args.file})
        else:
            say(f"Wrote profile {profile.name} to {args.file}.")
    elif args.json:
        emit_json({"exported": profile.name, "toml": toml_io.dumps(profile)})
    else:
        sys.stdout.write(toml_io.dumps(profile))
    return ExitCode.OK


def run_import(args: argparse.Namespace) -> ExitCode:
    profile = toml_io.read(args.file)
    with open_store() as store:
        if store.exists(profile.name) and not args.replace:
            raise BadInput(f"profile {profile.name} exists; add --replace to overwrite it")
        stored = store.put(profile)
        if store.active_name() is None:
            store.set_active(stored.name)
    if args.json:
        emit_json({"imported": stored.as_dict()})
    else:
        say(f"Imported profile {stored.name}.")
    return ExitCode.OK


def _jsonable(d: dict[str, object]) -> dict[str, object]:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}


def _verify_clinician(args: argparse.Namespace) -> None:
    """The clinician PIN (``--pin-stdin``, else asked on the terminal), counted and audited."""
    from app.commands.sessions import _read_secret
    from app.sessions.access import ClinicianAccess
    from app.sessions.schema import open_database

    conn = open_database(paths.database_path())
    try:
        ClinicianAccess(conn).verify(_read_secret(args, "Clinician PIN: "))
    finally:
        conn.close()


def run_device_ceiling(args: argparse.Namespace) -> ExitCode:
    with open_store() as store:
        if args.ceiling_ma is None:
            ceiling = store.device_ceiling_ma()
        else:
            _verify_clinician(args)
            ceiling = store.set_device_ceiling_ma(args.ceiling_ma, Role.CLINICIAN)
    if args.json:
        emit_json({"device_ceiling_ma": ceiling})
    else:
        say(f"device ceiling {ceiling:g} milliamps")
    return ExitCode.OK
