"""Start-up paths of the command line (issue 18, target 4): what a command does not import,
and that the shortcuts taken change no value and no message."""

from __future__ import annotations

import datetime as dt
import subprocess
import sys

import numpy as np
import pytest

from honed.store.queries import _iso
from honed.store.trends import _SECONDS_PER_DAY, _days, _iso_all


def _times() -> list[dt.datetime]:
    rng = np.random.default_rng(0)
    start = dt.datetime(2020, 1, 1)
    stamps = [start + dt.timedelta(microseconds=int(x)) for x in rng.integers(0, 10**15, 2000)]
    return stamps + [dt.datetime(1969, 12, 31, 23, 59, 59, 999_999), start]


def test_history_times_are_the_one_by_one_values_exactly():
    naive = _times()
    one_by_one = [s.replace(tzinfo=dt.UTC).timestamp() / _SECONDS_PER_DAY for s in naive]
    assert np.array_equal(_days(naive), np.array(one_by_one))
    assert _iso_all(naive) == tuple(_iso(s) for s in naive)
    aware = [s.replace(tzinfo=dt.timezone(dt.timedelta(hours=2))) for s in naive[:50]]
    assert np.array_equal(_days(aware), np.array([s.timestamp() / 86_400.0 for s in aware]))
    assert _iso_all(aware) == tuple(_iso(s) for s in aware)


@pytest.mark.slow
def test_a_command_of_strings_imports_neither_pydantic_nor_the_postgresql_dialect(tmp_path):
    from honed.store import open_store

    open_store(tmp_path / "s.db")  # an existing store at the head revision (no migration)
    code = (
        "import sys\n"
        "from honed.cli import main\n"
        f"sys.argv = ['honed', 'probe', 'history', '--probe', 'P', '--store', {str(tmp_path / 's.db')!r}]\n"  # noqa: E501
        "try:\n    main()\nexcept SystemExit:\n    pass\n"
        "print(sorted(m for m in sys.modules if m.startswith(('pydantic', "
        "'sqlalchemy.dialects.postgresql'))))\n"
        "print('sqlalchemy' in sys.modules)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    lines = done.stdout.strip().splitlines()
    assert lines[-2] == "[]"
    assert lines[-1] == "True"  # the store was opened: SQLAlchemy is needed
    assert "no calibrations of probe 'P'" in done.stderr


def test_values_that_need_coercion_still_get_typers(tmp_path, run):
    store = str(tmp_path / "s.db")
    history = ["probe", "history", "--probe", "P", "--store", store, "--baseline"]
    code, _, err = run([*history, "x"])
    assert code == 2
    assert "Invalid value for '--baseline'" in err
    assert "valid integer" in err
    code, _, err = run([*history, "3"])
    assert code == 1  # parsed; the empty store is the error
    assert "no calibrations of probe 'P'" in err
