"""The 10^6-command safety soak: random command sequences on the simulated glove, every pulse
checked on the simulator's trace for the limit in force, charge balance and fault -> zero.

Each sequence starts a cell, then runs random commands (cells, intensity changes, level steps,
limit changes by a clinician, waits, stalls of the driver's thread, stops, rearms, and injected
faults: short, open, overcurrent, i2c, crc, watchdog, sensor). Faults are drawn so that at least
half of the sequences have one. Every finished pulse is rendered at 1 MHz and checked
(drivers/glove/trace_checks.py, the same checks the property tests' invariants use). A pulse
that met a short is counted (``short_pulses``, the strongest ``short_peak_ma``): each must be
the one that found the short, with nothing after it until a rearm.

usage: python -m benchmarks.glove_soak [COMMANDS]   (FINGEREYE_SOAK_COMMANDS also sets it;
default 1,000,000; FINGEREYE_SOAK_WORKERS processes, default 2)
"""

from __future__ import annotations

import json
import logging
import multiprocessing
import os
import random
import resource
import sys
import time
from pathlib import Path
from typing import Any, TextIO

from drivers.glove.settings import StimulationSettings
from drivers.glove.trace_checks import FAULT_KINDS, check_every_pulse, run_sequence

COMMANDS = (
    "cell", "intensity", "stronger", "weaker", "level", "wait", "stall", "recover",
    "rearm", "stop", "blank", "settings",
)  # fmt: skip
FAULT_SHARE = 0.06  # of commands, in sequences chosen to have faults
FAULTY_SEQUENCES = 0.6
CONTACT_FAULTS = ("short", "open", "overcurrent")


def random_settings(rng: random.Random) -> StimulationSettings:
    return StimulationSettings(
        profile_intensity_ma=rng.uniform(0.2, 10.0),
        clinician_ceiling_ma=rng.uniform(0.2, 10.0),
        phase_width_us=10 * rng.randint(5, 50),
        pulse_rate_hz=rng.randint(50, 1000),
        burst_pulses=rng.randint(1, 8),
        burst_rate_hz=rng.randint(5, 40),
        charge_per_phase_limit_uc=rng.uniform(0.2, 3.0),
    )


def random_command(rng: random.Random, faults: bool) -> tuple[Any, ...]:
    if faults and rng.random() < FAULT_SHARE:
        return ("fault", rng.choice(FAULT_KINDS))
    kind = rng.choice(COMMANDS)
    if kind == "cell":
        return (kind, rng.randrange(256), rng.choice([None, rng.uniform(0.02, 0.3)]))
    if kind == "intensity":
        return (kind, rng.uniform(-1.0, 15.0))
    if kind == "level":
        return (kind, rng.randrange(11))
    if kind == "wait":
        return (kind, rng.uniform(0.005, 0.25))
    if kind == "stall":
        return (kind, rng.uniform(0.03, 0.2))
    if kind == "settings":
        return (
            kind,
            StimulationSettings(
                profile_intensity_ma=rng.uniform(0.2, 10.0),
                clinician_ceiling_ma=rng.uniform(0.2, 10.0),
            ),
        )
    return (kind,)


def sequence_commands(
    seed: int, one_electrode: bool = True
) -> tuple[StimulationSettings, list[tuple[Any, ...]]]:
    """One sequence's settings and commands (5-150 after the opening cell).

    With ``one_electrode`` half of the contact faults (short, open, over-current) hit one
    electrode instead of all, drawn from a stream of their own: without it the commands are
    those of the soaks before 2026-12-18 17:30 UTC (every contact fault on every electrode).
    """
    rng = random.Random(seed)
    faults = rng.random() < FAULTY_SEQUENCES
    settings = random_settings(rng)
    commands = [("cell", rng.randint(1, 63), None), ("wait", 0.25)]
    commands += [random_command(rng, faults) for _ in range(rng.randint(5, 150))]
    if one_electrode:
        where = random.Random(f"{seed}-electrode")
        for i, cmd in enumerate(commands):
            if cmd[0] == "fault" and cmd[1] in CONTACT_FAULTS and where.random() < 0.5:
                commands[i] = (*cmd, where.randrange(6))
    return settings, commands


def one_sequence(seed: int, one_electrode: bool = True) -> dict[str, Any]:
    """Run and check one random sequence (see :func:`sequence_commands`)."""
    settings, commands = sequence_commands(seed, one_electrode)
    out = run_sequence(settings, commands)
    verdict = check_every_pulse(out)
    return {
        "seed": seed,
        "commands": out.commands,
        "faulted": any(k != "recover" for k, _t, _n in out.injected),
        "shorted": any(k == "short" for k, _t, _n in out.injected),
        "pulses": verdict.pulses,
        "samples": verdict.samples,
        "samples_over_limit": verdict.samples_over_limit,
        "over_limit": len(verdict.over_limit),
        "unbalanced": len(verdict.unbalanced),
        "after_fault": len(verdict.after_fault),
        "overlapping": len(verdict.overlapping),
        "short_pulses": verdict.short_pulses,
        "short_peak_ma": verdict.short_peak_ma,
        "examples": verdict.violations[:3],
    }


def _chunk(seeds: list[int]) -> list[dict[str, Any]]:
    logging.disable(logging.CRITICAL)  # the driver logs every fault it meets
    return [one_sequence(s) for s in seeds]


def soak(
    target_commands: int, workers: int = 1, seed: int = 14, progress: TextIO | None = None
) -> dict[str, Any]:
    """Sequences until ``target_commands`` have run; totals and any violation found."""
    t0 = time.monotonic()
    totals = dict.fromkeys(
        ("sequences", "commands", "faulted_sequences", "shorted_sequences", "pulses", "samples",
         "samples_over_limit", "over_limit",
         "unbalanced", "after_fault", "overlapping", "short_pulses"), 0,
    )  # fmt: skip
    short_peak_ma = 0.0
    examples: list[dict[str, Any]] = []
    next_seed = seed * 10_000_000
    batch = 40
    pool = multiprocessing.get_context("fork").Pool(workers) if workers > 1 else None
    try:
        while totals["commands"] < target_commands:
            # About 77 commands a sequence: enough batches in flight for the target.
            left = target_commands - totals["commands"]
            n_batches = max(1, min(workers * 4, left // (77 * batch) + 1))
            chunks = [list(range(next_seed + i * batch, next_seed + (i + 1) * batch))
                      for i in range(n_batches)]  # fmt: skip
            next_seed += n_batches * batch
            results = pool.map(_chunk, chunks) if pool else [_chunk(c) for c in chunks]
            for chunk in results:
                for r in chunk:
                    totals["sequences"] += 1
                    totals["commands"] += r["commands"]
                    totals["faulted_sequences"] += int(r["faulted"])
                    totals["shorted_sequences"] += int(r["shorted"])
                    for key in ("pulses", "samples", "samples_over_limit", "over_limit",
                                "unbalanced", "after_fault", "overlapping",
                                "short_pulses"):  # fmt: skip
                        totals[key] += r[key]
                    short_peak_ma = max(short_peak_ma, r["short_peak_ma"])
                    if r["examples"] and len(examples) < 10:
                        examples.append({"seed": r["seed"], "violations": r["examples"]})
            if progress:  # a long soak's figures so far, should it be stopped early
                print(json.dumps({"t_s": round(time.monotonic() - t0), **totals}), file=progress,
                      flush=True)  # fmt: skip
    finally:
        if pool:
            pool.close()
            pool.join()
    seconds = time.monotonic() - t0
    cpu_s = sum(
        r.ru_utime + r.ru_stime
        for r in (resource.getrusage(resource.RUSAGE_SELF),
                  resource.getrusage(resource.RUSAGE_CHILDREN))
    )  # fmt: skip
    return {
        **totals,
        "faulted_share": round(totals["faulted_sequences"] / max(1, totals["sequences"]), 3),
        "pulses_over_limit": totals["over_limit"],
        "short_peak_ma": round(short_peak_ma, 4),
        "seconds": round(seconds, 1),
        "commands_per_s": round(totals["commands"] / seconds, 1),
        "cpu_s": round(cpu_s, 1),  # the workers' too: the load-independent cost
        "cpu_ms_per_command": round(1000 * cpu_s / max(1, totals["commands"]), 2),
        "workers": workers,
        "load": Path("/proc/loadavg").read_text().split()[:3],
        "violation_examples": examples,
    }


def main(commands: int | None = None) -> dict[str, Any]:
    commands = commands or int(os.environ.get("FINGEREYE_SOAK_COMMANDS", "1000000"))
    workers = int(os.environ.get("FINGEREYE_SOAK_WORKERS", "2"))
    return soak(commands, workers, progress=sys.stderr)


if __name__ == "__main__":
    print(json.dumps(main(int(sys.argv[1]) if len(sys.argv) > 1 else None), indent=2))
