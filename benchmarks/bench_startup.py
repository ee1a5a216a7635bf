"""Start-up of the command line (issue 9): wall time of whole ``honed`` processes.

Measures ``python -c pass`` (the floor: the interpreter alone), ``honed --version``,
``honed --help``, a whole ``honed doe fit`` of the paper's 20 runs (Subhas et al., Table 3,
the embedded data written to a CSV as the ``doe fit`` tests do) and a whole ``honed probe
history`` over a SQLite store of 10⁴ calibrations (``benchmarks.bench_store``), each as the median of
``REPEATS`` fresh processes, interleaved so that a change of load hits all of them, and prints
each as seconds and as a ratio to ``python -c pass`` of the same run, with the load average.
Targets: ``--version`` and ``--help`` <= 0.3 s, ``doe fit`` <= 1.0 s end to end, ``probe history``
<= 0.5 s (issue 18).
``python -m benchmarks startup`` runs only this; ``-X importtime`` of ``doe fit`` says where
the time goes (:func:`import_profile`).
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPEATS = 9
HISTORY = "honed probe history (10^4 calibrations)"
TARGETS_S = {
    "honed --version": 0.3,
    "honed --help": 0.3,
    "honed doe fit (20 runs)": 1.0,
    HISTORY: 0.5,
}
FACTORS = ["v=10:38", "f=0.04:0.22", "d=0.25:1", "alpha=-6:6", "r=0.4:1.2"]


def _honed() -> list[str]:
    """The installed console script next to this interpreter (``python -m honed`` if none)."""
    script = Path(sys.executable).with_name("honed")
    return [str(script)] if script.exists() else [sys.executable, "-m", "honed"]


def _commands(data: Path, store: Path | None = None) -> dict[str, list[str]]:
    honed = _honed()
    fit = [*honed, "doe", "fit", str(data), "--response", "T"]
    for factor in FACTORS:
        fit += ["--factor", factor]
    commands = {
        "python -c pass": [sys.executable, "-c", "pass"],
        "honed --version": [*honed, "--version"],
        "honed --help": [*honed, "--help"],
        "honed doe fit (20 runs)": fit,
    }
    if store is not None:
        commands[HISTORY] = [*honed, "probe", "history", "--probe", "PLT-7", "--store", str(store)]
    return commands


def _history_store(folder: Path) -> Path | None:
    """A SQLite store of 10⁴ calibrations of probe PLT-7 (None without SQLAlchemy)."""
    try:
        from benchmarks.bench_store import _history_store as fill
        from honed.store import open_store
    except ImportError:  # pragma: no cover - the store extra is not installed
        return None
    path = folder / "history.sqlite3"
    fill(open_store(path))
    return path


def _once(command: list[str]) -> tuple[float, float]:
    """Wall seconds and CPU seconds (user + system) of one fresh process."""
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def _load() -> str:
    try:
        return ", ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:  # pragma: no cover - not on every platform
        return "unknown"


def compile_bytecode() -> float:
    """Byte-compile this environment's packages and honed's sources; return the seconds taken.

    ``pip install`` writes ``.pyc`` files for what it installs (an end user's start-up reads
    them); an environment installed with ``--no-compile`` under ``PYTHONDONTWRITEBYTECODE=1``
    has none, and every start-up then compiles each module from source: ``honed probe
    history`` took 1.1-1.3 s that way against 0.54 s with bytecode (load 2).  So the timed
    processes get the bytecode a user has; compiling is outside the timed region.
    """
    import compileall
    import sysconfig

    import honed

    start = time.perf_counter()
    folders = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    folders.add(str(Path(honed.__file__).resolve().parent))
    for folder in sorted(folders):
        compileall.compile_dir(folder, quiet=2, workers=0)
    return time.perf_counter() - start


def measure(repeats: int = REPEATS) -> dict[str, list[tuple[float, float]]]:
    """(wall, CPU) seconds of each command over ``repeats`` interleaved rounds (one warm-up
    round first).  On a loaded machine the wall time grows with the load and the CPU time does
    not: on an idle core the two agree."""
    from honed.io.doe import read_paper_table3

    with tempfile.TemporaryDirectory() as folder:
        data = Path(folder) / "subhas2000_table3.csv"
        read_paper_table3().to_csv(data, index=False)
        commands = _commands(data, _history_store(Path(folder)))
        for command in commands.values():  # warm the file cache (and .pyc files)
            _once(command)
        times: dict[str, list[tuple[float, float]]] = {name: [] for name in commands}
        for _ in range(repeats):
            for name, command in commands.items():
                times[name].append(_once(command))
    return times


def import_profile(top: int = 10, name: str = "honed doe fit (20 runs)") -> list[tuple[str, float]]:
    """Where command ``name`` spends its import time: self time summed per top-level package."""
    from honed.io.doe import read_paper_table3

    with tempfile.TemporaryDirectory() as folder:
        data = Path(folder) / "t3.csv"
        read_paper_table3().to_csv(data, index=False)
        store = _history_store(Path(folder)) if name == HISTORY else None
        command = [sys.executable, "-X", "importtime", "-m", "honed"]
        command += _commands(data, store)[name][len(_honed()) :]
        done = subprocess.run(command, capture_output=True, text=True, check=True)
    totals: dict[str, float] = {}
    for line in done.stderr.splitlines():
        if not line.startswith("import time:") or "cumulative" in line:
            continue
        own, _, name = (part.strip() for part in line[len("import time:") :].split("|"))
        package = name.split(".")[0]
        if package == "honed":
            package = ".".join(name.split(".")[:3])  # honed.doe.rsm, honed.io.tables, ...
        totals[package] = totals.get(package, 0.0) + int(own) / 1e6
    return sorted(totals.items(), key=lambda r: -r[1])[:top]


def _yes(ok: bool) -> str:
    return "yes" if ok else "NO"


def main() -> None:
    compiled = compile_bytecode()
    load_before = _load()
    times = measure()
    floor = statistics.median(w for w, _ in times["python -c pass"])
    floor_cpu = statistics.median(c for _, c in times["python -c pass"])
    print(f"Command-line start-up: median of {REPEATS} fresh processes each (interleaved)")
    print(f"load average before / after (1, 5, 15 min): {load_before} / {_load()}")
    print(f"(packages and honed byte-compiled first, as pip install leaves them: {compiled:.1f} s)")
    print()
    print(
        "| command | wall median [s] | wall min [s] | ratio to python -c pass | CPU median [s] "
        "| CPU ratio | target | met (wall / CPU) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name, values in times.items():
        wall = statistics.median(w for w, _ in values)
        cpu = statistics.median(c for _, c in values)
        target = TARGETS_S.get(name)
        met = "" if target is None else f"{_yes(wall <= target)} / {_yes(cpu <= target)}"
        print(
            f"| {name} | {wall:.3f} | {min(w for w, _ in values):.3f} | {wall / floor:.1f}x | "
            f"{cpu:.3f} | {cpu / max(floor_cpu, 1e-3):.1f}x | "
            f"{'' if target is None else f'<= {target:g} s'} | {met} |"
        )
    if HISTORY in times:
        from benchmarks._summary import record

        wall = statistics.median(w for w, _ in times[HISTORY])
        record(
            "honed probe history start-up (10^4 calibrations)",
            f"{wall:.3f} s wall median (CPU {statistics.median(c for _, c in times[HISTORY]):.3f} s)",
            vs_naive=f"{wall / floor:.0f}x python -c pass",
            target="<= 0.5 s",
            met=wall <= 0.5,
        )
    print()
    for command in ("honed doe fit (20 runs)", HISTORY):
        if command not in times:
            continue
        print(f"import time of `{command}` by package (self time summed, one run):")
        for name, seconds in import_profile(name=command):
            print(f"  {name:<24} {seconds:.3f} s")


if __name__ == "__main__":
    main()
