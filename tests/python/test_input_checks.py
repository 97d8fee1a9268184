"""What the module refuses, and how: dicts and lists that contain themselves or nest too deep
(checked in a child process, so that a crash fails the test), values JSON cannot hold (NaN, inf,
huge integers, lone surrogates), a controller's name() that is no str, the argument checks of
scoreboard(), register_controller(), run(), a controller's output and state_from_si(); and
every error of the core arrives as one of the module's exception classes."""

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import ctol
from conftest import short_scenario


def run_child(code):
    """Runs `code` in a fresh Python with the module; its stdout, failing on any crash."""
    child = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                           text=True, timeout=120, env=os.environ)
    assert child.returncode == 0, f"exit {child.returncode}: {child.stderr[-2000:]}"
    return child.stdout


REFUSED = """
    import ctol
    def refused(call):
        try:
            call()
        except ctol.InputError as e:
            print(type(e).__name__ + ": " + str(e))
        else:
            print("accepted")
    fig6 = ctol.load_scenario_dict(str(ctol.scenario_path("fig6")))
"""


@pytest.mark.parametrize("call", [
    "ctol.make_command('noe', value)",
    "ctol.aircraft_from_dict(value)",
    "ctol.scenario_from_dict(dict(fig6, command=value))",
    "ctol.run(dict(fig6, command=value))",
    "ctol.run(fig6, method='feedback_only', parameters=value)",
])
def test_a_dict_or_list_that_contains_itself_is_refused(call):
    out = run_child(REFUSED + f"""
    value = {{}}
    value["a"] = value
    refused(lambda: {call})
    value = {{"a": []}}
    value["a"].append(value["a"])
    refused(lambda: {call})
    """)
    lines = out.splitlines()
    assert len(lines) == 2
    assert lines[0].endswith(".a: contains itself (a dict or list cannot hold itself in JSON)")
    assert lines[1].endswith(".a[0]: contains itself (a dict or list cannot hold itself in JSON)")


@pytest.mark.parametrize("call", [
    "ctol.make_command('noe', value)",
    "ctol.aircraft_from_dict(value)",
    "ctol.scenario_from_dict(dict(fig6, command=value))",
    "ctol.run(fig6, method='feedback_only', parameters=value)",
])
@pytest.mark.parametrize("levels", [100, 30000, 1000000])
def test_nesting_deeper_than_the_file_readers_allow_is_refused(call, levels):
    out = run_child(REFUSED + f"""
    value = {{}}
    for _ in range({levels}):
        value = {{"a": value}}
    refused(lambda: {call})
    value = []
    for _ in range({levels}):
        value = [value]
    refused(lambda: {call})
    """)
    lines = out.splitlines()
    assert len(lines) == 2
    for line in lines:
        assert line.startswith("InputError: ") or line.startswith("ParameterError: ")
        assert line.endswith("nested deeper than 64 levels (the limit of the suite's JSON)")


def test_a_value_used_twice_is_no_cycle():
    shared = {"height_m": 300.0}
    aircraft = ctol.dc8().to_dict()
    doc = {"x": shared, "y": [shared, shared]}
    assert ctol.make_command("noe", shared).describe() == ctol.make_command("noe", {"height_m": 300.0}).describe()
    with pytest.raises(ctol.InputError, match="aircraft") as error:
        ctol.aircraft_from_dict(dict(aircraft, extra=doc))
    assert "contains itself" not in str(error.value)


@pytest.mark.parametrize("value, text", [
    (float("nan"), "scenario.duration_s: nan is not a finite number (JSON holds finite numbers only)"),
    (float("inf"), "scenario.duration_s: inf is not a finite number (JSON holds finite numbers only)"),
    (np.float64("-inf"), "scenario.duration_s: -inf is not a finite number (JSON holds finite numbers only)"),
    (10**400, "scenario.duration_s: an integer of 1329 bits is out of range: must be in [-2^63, 2^64)"),
    (-2**63 - 1, "scenario.duration_s: -9223372036854775809 is out of range: must be in [-2^63, 2^64)"),
])
def test_numbers_json_cannot_hold_are_refused_by_name(fig6_dict, value, text):
    with pytest.raises(ctol.InputError) as error:
        ctol.scenario_from_dict(dict(fig6_dict, duration_s=value))
    assert str(error.value) == text
    with pytest.raises(ctol.InputError, match=r"^parameters\.height_m: "):
        ctol.make_command("noe", {"height_m": value})


def test_the_largest_integers_json_holds_pass(fig6_dict):
    for value in (2**64 - 1, -2**63):
        with pytest.raises(ctol.ScenarioError, match="duration_s"):  # out of the scenario's range
            ctol.scenario_from_dict(dict(fig6_dict, duration_s=value))


def test_a_lone_surrogate_is_refused_by_name(fig6_dict):
    with pytest.raises(ctol.InputError) as error:
        ctol.scenario_from_dict(dict(fig6_dict, description="ab\ud800"))
    assert str(error.value) == ("scenario.description: a str that is not valid Unicode "
                                "(a lone surrogate at index 2): strings must encode as UTF-8")
    with pytest.raises(ctol.InputError) as error:
        ctol.scenario_from_dict(dict(fig6_dict, **{"\udcff": 1}))
    assert str(error.value) == ("scenario: a key that is not valid Unicode (a lone surrogate at "
                                "index 0): strings must encode as UTF-8")
    with pytest.raises(ctol.InputError, match="a key that is not a string"):
        ctol.scenario_from_dict(dict(fig6_dict, **{"x": {1: 2}}))


@pytest.fixture(scope="module")
def short(fig6_dict):
    return ctol.scenario_from_dict(short_scenario(fig6_dict, 1.0), file="fig6_short")


class Trim(ctol.Controller):
    def output(self, t, plant):
        return 0.1, 0.0


class NamedByNumber(Trim):
    def name(self):
        return 3


def test_a_name_that_is_no_str_is_refused(short):
    with pytest.raises(TypeError) as error:
        ctol.run(short, controller=NamedByNumber())
    assert str(error.value) == "controller: name() must return a str, not int"


@pytest.mark.parametrize("scenarios, methods, text", [
    ([], None, "scoreboard: scenarios is an empty list (None: every scenario of the folder)"),
    (None, [], "scoreboard: methods is an empty list (None: every registered controller)"),
    ("fig6", None, "scoreboard: scenarios must be a list of names, not a str ('fig6': give ['fig6'])"),
    (None, "feedback_only", "scoreboard: methods must be a list of names, not a str "
                            "('feedback_only': give ['feedback_only'])"),
    (["fig6", "fig6"], None, "scoreboard: scenarios: 'fig6' is listed twice"),
    (None, ["feedback_only", "feedback_only"], "scoreboard: methods: 'feedback_only' is listed twice"),
    ([3], None, "scoreboard: scenarios[0] must be a str, not int"),
    (None, [""], "scoreboard: methods[0] is an empty name"),
    (7, None, "scoreboard: scenarios must be a list of names, not int"),
])
def test_scoreboard_checks_its_name_lists(scenarios, methods, text):
    with pytest.raises(ctol.InputError) as error:
        ctol.scoreboard(scenarios, methods)
    assert str(error.value) == text


NAME_RULE = "is not a registered name (1 to 64 characters: a letter, then letters, digits, '_' or '-')"


@pytest.mark.parametrize("name, factory, error, text", [
    ("", Trim, ctol.InputError, "register_controller: name '' " + NAME_RULE),
    ("a,b", Trim, ctol.InputError, "register_controller: name 'a,b' " + NAME_RULE),
    ("a|b", Trim, ctol.InputError, "register_controller: name 'a|b' " + NAME_RULE),
    ("a" * 65, Trim, ctol.InputError, "register_controller: name '" + "a" * 38 + "..." + "a" * 19
                                      + "' (65 bytes) " + NAME_RULE),
    ("python_dict", dict, TypeError, "register_controller: factory dict is a class that is not a "
                                     "ctol.Controller subclass"),
    ("python_instance", Trim(), TypeError, "register_controller needs a ctol.Controller subclass "
                                           "or a function returning one"),
])
def test_register_controller_checks_its_arguments(name, factory, error, text):
    with pytest.raises(error) as raised:
        ctol.register_controller(name, factory)
    assert str(raised.value) == text
    assert name not in [m["name"] for m in ctol.list_methods()]


def test_run_takes_a_method_or_a_controller_not_both(short):
    with pytest.raises(ctol.InputError) as error:
        ctol.run(short, method="feedback_only", controller=Trim())
    assert str(error.value) == "run: method and controller given; fly one of them"
    assert ctol.run(short).row["method"] == "feedforward_feedback"
    assert ctol.run(short, controller=Trim()).row["method"] == "Trim"


class ReturnsColumn(ctol.Controller):
    def output(self, t, plant):
        return np.array([[0.1], [0.0]])


class ReturnsArray(ctol.Controller):
    def output(self, t, plant):
        return np.array([0.1, 0.0])


class ReturnsThree(ctol.Controller):
    def output(self, t, plant):
        return 0.1, 0.0, 0.0


def test_a_control_pair_is_two_numbers(short):
    for controller, shape in ((ReturnsColumn(), "ndarray of shape (2, 1)"),
                              (ReturnsThree(), "tuple of 3 items")):
        result = ctol.run(short, controller=controller)
        assert result.verdict == "controller_error"
        assert result.message == ("output(t, plant) must return (u_x, u_m), two numbers, or a "
                                  f"ctol.ControllerOutput, not a {shape} (at t = 0 s)")
    assert ctol.run(short, controller=ReturnsArray()).verdict != "controller_error"
    assert ctol.run(short, controller=Trim()).verdict != "controller_error"


@pytest.mark.parametrize("g", [0.0, -9.81, float("nan"), float("inf")])
def test_state_conversions_need_a_positive_g(g):
    for convert in (ctol.state_from_si, ctol.state_to_si):
        with pytest.raises(ctol.InputError) as error:
            convert(np.ones(6), g)
        assert str(error.value) == f"g: {g:g} m/s^2 must be a positive finite number"


def test_json_errors_of_the_core_are_input_errors(tmp_path, source_dir):
    text = (source_dir / "scenarios" / "fig6.json").read_text()
    document = json.loads(text)
    document["duration_s"] = "OVERFLOW"
    path = tmp_path / "big.json"
    path.write_text(json.dumps(document).replace('"OVERFLOW"', "1e400"))
    for read in (ctol.load_scenario, ctol.load_scenario_dict):
        with pytest.raises(ctol.InputError, match="1e400"):
            read(str(path))
