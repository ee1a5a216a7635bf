"""The error hierarchy callers rely on."""

from __future__ import annotations

import pytest

from honed import DegenerateError, HonedError, HonedWarning, InputError


@pytest.mark.parametrize("cls", [InputError, DegenerateError])
def test_errors_are_honed_and_value_errors(cls: type[Exception]) -> None:
    assert issubclass(cls, HonedError)
    assert issubclass(cls, ValueError)
    with pytest.raises(HonedError, match="boom"):
        raise cls("boom")


def test_warning_is_a_user_warning() -> None:
    assert issubclass(HonedWarning, UserWarning)
    assert not issubclass(HonedWarning, HonedError)
