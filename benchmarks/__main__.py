"""``make bench``: run every ``benchmarks/bench_*.py`` module's ``main()`` in turn.

Each benchmark measures honed, the naive baseline and the best peer side by side in one run
and prints their ratios.  ``python -m benchmarks NAME`` runs only the modules whose name
contains NAME.
"""

from __future__ import annotations

import importlib
import pkgutil
import platform
import sys
import time

import numpy as np

import benchmarks
from benchmarks._summary import load_average, recorded, table


def _machine() -> str:
    import os

    return (
        f"{platform.machine()} {platform.processor() or ''} · {os.cpu_count()} cores · "
        f"Python {platform.python_version()} · numpy {np.__version__}"
    )


def main(argv: list[str]) -> int:
    wanted = argv[0] if argv else ""
    names = sorted(
        m.name
        for m in pkgutil.iter_modules(benchmarks.__path__)
        if m.name.startswith("bench_") and wanted in m.name
    )
    if not names:
        print(f"no benchmark matches {wanted!r}", file=sys.stderr)
        return 1
    print(f"machine: {_machine()}")
    for name in names:
        module = importlib.import_module(f"benchmarks.{name}")
        print(f"\n=== {name} (load average {load_average()}) ===", flush=True)
        start = time.perf_counter()
        module.main()
        print(
            f"({name}: {time.perf_counter() - start:.1f} s; load average {load_average()})",
            flush=True,
        )
    rows = recorded()
    if rows:
        print("\n=== targets of this run (issue 18) ===")
        print(table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
