"""House conventions of the public signatures (issue 9 item 3).

Randomness is ``rng: numpy.random.Generator | int | None`` and a confidence level is ``level=``
in every public function of the core, the io layer and the workflows.  An older keyword
(``seed=``, ``confidence=``, ``coverage=``) may stay for one release as a deprecated alias
(``honed._validation.renamed_keyword``, a DeprecationWarning): those are listed here, each next
to the function that still accepts it, so that removing them later is one edit of this list.
"""

from __future__ import annotations

import functools
import importlib
import inspect
import pkgutil

import pytest

# imports every module of the core, io and workflows (about a second the first time)
pytestmark = pytest.mark.slow

#: The packages whose public signatures follow the conventions.
PACKAGES = ("honed.geometry", "honed.probe", "honed.doe", "honed.edge", "honed.spc", "honed.io")
EXTRA_MODULES = ("honed.parallel", "honed.workflows")

#: Older keyword names kept for one release (a DeprecationWarning), by function.
DEPRECATED = {
    ("honed.probe.uncertainty", "run_monte_carlo"): {"seed", "coverage"},
    ("honed.probe.uncertainty", "evaluate_uncertainty"): {"seed"},
    ("honed.probe.uncertainty", "summarize_trials"): {"seed"},
    ("honed.doe.robustness", "evaluate_robustness"): {"seed"},
    ("honed.edge.forces", "analyze_forces"): {"confidence"},
}

#: Left as they are, with the reason.
EXEMPT = {
    # the block grid needs a root seed (an int or SeedSequence); documented there
    ("honed.parallel", "map_chunks"): {"seed"},
    ("honed.parallel", "iter_chunks"): {"seed"},
    # the integer seed is part of the result (Experiment.seed, "seeds 0..49" in the tables),
    # which a Generator could not be: a simulated experiment is named by its seed
    ("honed.probe.simulate", "simulate_experiment"): {"seed"},
    ("honed.probe.simulate", "simulate_tables"): {"seed"},
    # studies: a root integer mixed with the mode and loss (SeedSequence([seed, mode, loss])),
    # so that each row of the study tables is reproducible on its own
    ("honed.probe.reference", "run_known_answer_suite"): {"seed"},
    ("honed.probe.studies", "run_coverage_study"): {"seed"},
    ("honed.probe.studies", "run_outlier_study"): {"seed"},
}

OLD_NAMES = {"seed", "random_state", "confidence", "coverage", "conf_level", "confidence_level"}


def _modules() -> list[str]:
    names = list(EXTRA_MODULES)
    for package in (*PACKAGES, "honed.workflows"):
        mod = importlib.import_module(package)
        names.append(package)
        names.extend(
            info.name
            for info in pkgutil.walk_packages(mod.__path__, prefix=package + ".")
            if not info.name.rsplit(".", 1)[-1].startswith("_")
        )
    return sorted(set(names))


def _public_callables(module_name: str):
    module = importlib.import_module(module_name)
    for name, obj in vars(module).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module_name:
            continue
        if inspect.isfunction(obj):
            yield name, obj
        elif inspect.isclass(obj):
            for meth_name, meth in vars(obj).items():
                if inspect.isfunction(meth) and not meth_name.startswith("_"):
                    yield f"{name}.{meth_name}", meth


@functools.cache
def _signatures() -> tuple[tuple[str, str, inspect.Signature], ...]:
    return tuple(
        (module_name, name, inspect.signature(func))
        for module_name in _modules()
        for name, func in _public_callables(module_name)
    )


def test_randomness_is_rng_and_the_level_is_level():
    offending = []
    for module_name, name, sig in _signatures():
        key = (module_name, name)
        allowed = DEPRECATED.get(key, set()) | EXEMPT.get(key, set())
        for param in sig.parameters.values():
            if param.name in OLD_NAMES and param.name not in allowed:
                offending.append(f"{module_name}.{name}({param.name}=)")
    assert not offending, "use rng= / level= (issue 9 item 3): " + ", ".join(offending)


def test_rng_parameters_take_a_generator_an_int_or_none():
    narrow = []
    for module_name, name, sig in _signatures():
        for param in sig.parameters.values():
            if param.name != "rng" or param.annotation is inspect.Parameter.empty:
                continue
            text = str(param.annotation)
            if not all(word in text for word in ("Generator", "int", "None")):
                narrow.append(f"{module_name}.{name}(rng: {text})")
    assert not narrow, "rng is Generator | int | None everywhere: " + ", ".join(narrow)


@pytest.mark.parametrize(("where", "names"), sorted(DEPRECATED.items()))
def test_deprecated_aliases_are_keyword_only_and_default_to_none(where, names):
    module_name, name = where
    sig = inspect.signature(getattr(importlib.import_module(module_name), name))
    for old in names:
        param = sig.parameters[old]
        assert param.kind is inspect.Parameter.KEYWORD_ONLY and param.default is None
