"""The ctol suite from Python (docs/python.md).

Aircraft and scenarios, runs judged by their scenario's specification (the scoreboard's own
cell, so the numbers are the C++ programs' to the last digit), the scoreboard, the building
blocks of the paper's controller, and controllers written in Python flown on the C++ plant.

    import ctol
    result = ctol.run(ctol.load_scenario(ctol.scenario_path("fig6")))
    print(result.verdict, result.metrics["max_total_error_m"])
"""

import pathlib

from . import _core
from ._core import *  # noqa: F401,F403  (the module's functions and classes)
from ._core import (  # noqa: F401  (named for readers and linters)
    Controller,
    ControllerOutput,
    Error,
    InputError,
    ParameterError,
    ScenarioError,
    DesignError,
    TransformError,
    SimulationError,
    InversionError,
    HealthCheckError,
    falsify,
    list_falsifiers,
    run,
)
from ._locations import SCENARIO_FOLDER

__all__ = [name for name in dir(_core) if not name.startswith("_")] + [
    "SCENARIO_FOLDER",
    "scenario_path",
    "scoreboard",
]


def scenario_path(name):
    """The path of the suite's scenario file `name` (without ".json")."""
    return SCENARIO_FOLDER / (name + ".json")


def _names(value, what, every):
    """The names of a scoreboard() argument: None for every one, else a list of distinct,
    non-empty strs (InputError otherwise, as the command line refuses them)."""
    if value is None:
        return []
    if isinstance(value, str):
        raise InputError(f"scoreboard: {what} must be a list of names, not a str "
                         f"({value!r}: give [{value!r}])")
    try:
        names = list(value)
    except TypeError:
        raise InputError(f"scoreboard: {what} must be a list of names, "
                         f"not {type(value).__name__}") from None
    if not names:
        raise InputError(f"scoreboard: {what} is an empty list (None: {every})")
    for i, name in enumerate(names):
        if not isinstance(name, str):
            raise InputError(f"scoreboard: {what}[{i}] must be a str, not {type(name).__name__}")
        if not name:
            raise InputError(f"scoreboard: {what}[{i}] is an empty name")
        if name in names[:i]:
            raise InputError(f"scoreboard: {what}: {name!r} is listed twice")
    return names


def scoreboard(scenarios=None, methods=None, *, scenario_folder=None, threads=0):
    """Flies every scenario (names in `scenario_folder`, default the suite's) with every method
    (registered names, default all, Python controllers registered by name included) and returns
    the rows of the scoreboard's fixed schema (docs/scoreboard.md), one dict each, scenario by
    scenario and in each the methods in the registry's order. `scenarios` and `methods` are None
    (every one) or lists of distinct names. An interrupt (Ctrl-C, or KeyboardInterrupt or
    SystemExit raised in a Python controller) stops the board after the cells in flight and is
    raised."""
    chosen_scenarios = _names(scenarios, "scenarios", "every scenario of the folder")
    chosen_methods = _names(methods, "methods", "every registered controller")
    folder = pathlib.Path(scenario_folder) if scenario_folder is not None else SCENARIO_FOLDER
    return _core._scoreboard(chosen_scenarios, chosen_methods, str(folder), threads)
