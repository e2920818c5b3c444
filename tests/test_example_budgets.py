"""Every LTLf property runs the profile's full example count (10,000 under "ci", which is what
`make test` runs): a property quietly given fewer examples fails here."""

from __future__ import annotations

import importlib
import inspect
from pathlib import Path

import pytest
from hypothesis import settings

# every LTLf test module (a new one is covered without being listed), and the LTLf properties
# of the verifier's fuzz tests
LTLF_MODULES = (*sorted(p.stem for p in Path(__file__).parent.glob("test_ltlf_*.py")),
                "test_fuzz_properties")
# checks of the test generators themselves, or properties over whole random devices (their
# budget is set and explained where they are defined), not properties of the LTLf engine
EXEMPT = {"test_strategies_generate_formulas_and_nonempty_traces",
          "test_verifiers_agree_on_random_devices"}


def _properties() -> list:
    out = []
    for name in LTLF_MODULES:
        try:
            module = importlib.import_module(name)
        except pytest.skip.Exception:  # its optional reference tools are missing: it skips too
            continue
        for fname, fn in inspect.getmembers(module, inspect.isfunction):
            if getattr(fn, "is_hypothesis_test", False) and fname not in EXEMPT:
                out.append(pytest.param(name, fname, fn._hypothesis_internal_use_settings,
                                        id=f"{name}.{fname}"))
    return out


def test_the_ci_profile_asks_for_ten_thousand_examples() -> None:
    assert settings.get_profile("ci").max_examples >= 10_000


@pytest.mark.parametrize(("module", "name", "chosen"), _properties())
def test_property_runs_the_profiles_full_count(module: str, name: str,
                                               chosen: settings) -> None:
    assert chosen.max_examples >= settings.default.max_examples, \
        f"{module}.{name} runs {chosen.max_examples} examples, not the profile's " \
        f"{settings.default.max_examples}"
