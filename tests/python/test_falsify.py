"""ctol.falsify searches a falsification problem (a file or a dict) for a registered controller
or a Python one and returns the row the falsify program writes, to the last digit; the same seed
makes the same row; the paper's controller survives noe_gentle and naive inversion falls at
once on noe_box; a Python controller is falsified as a registered one is; bad arguments raise
the module's errors; the GIL is released while the core runs, and Ctrl-C ends a long search
within about a simulation."""

import copy
import csv
import json
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import ctol
from interrupted_child import interrupt_child
from test_controller import PitchPd

ROW_TYPES = {
    "system": str, "property": str, "controller": str, "falsifier": str, "seed": int,
    "budget": int, "simulations": int, "time_s": float, "falsified": bool, "robustness": float,
    "best_robustness": float, "input": list, "input_names": list, "verdict": str,
    "worst_limit": str, "worst_time_s": float, "message": str, "trace": list,
}


@pytest.fixture(scope="module")
def problems(source_dir):
    return source_dir / "scenarios" / "falsification"


def without_time(row):
    return {key: value for key, value in row.items() if key != "time_s"}


def test_the_row_has_the_programs_keys_and_types(problems):
    row = ctol.falsify(problems / "noe_gentle.json", budget=5)
    assert set(row) == set(ROW_TYPES)
    for key, kind in ROW_TYPES.items():
        assert type(row[key]) is kind, f"{key}: {type(row[key]).__name__}"
    assert row["system"] == "dc8" and row["property"] == "noe_gentle"
    assert row["controller"] == "feedforward_feedback" and row["falsifier"] == "random"
    assert row["seed"] == 0 and row["budget"] == 5
    assert row["input_names"] == ["height_m", "duration_s"]
    assert all(type(x) is float for x in row["input"] + row["trace"])
    assert 20.0 <= row["input"][0] <= 150.0 and 90.0 <= row["input"][1] <= 120.0
    assert row["time_s"] > 0.0


def test_the_paper_controller_survives_the_gentle_box(problems):
    row = ctol.falsify(str(problems / "noe_gentle.json"), method="feedforward_feedback", budget=5)
    assert not row["falsified"] and row["verdict"] == "pass" and row["message"] == ""
    assert row["simulations"] == 5 == len(row["trace"])
    assert row["robustness"] > 0.0
    assert row["robustness"] == row["best_robustness"] == min(row["trace"])
    assert row["trace"].index(row["robustness"]) == 4  # measured: 0.318, 0.269, 0.265, 0.195, 0.165


def test_naive_inversion_falls_at_the_first_simulation(problems):
    row = ctol.falsify(problems / "noe_box.json", method="naive_inversion", budget=300)
    assert row["falsified"] and row["simulations"] == 1 <= row["budget"]
    assert row["verdict"] == "diverged" and row["message"].startswith("diverged at t = ")
    assert row["robustness"] <= -1.0 and row["trace"] == [row["robustness"]]


@pytest.mark.parametrize("budget", [1, 2, 7])
def test_a_search_spends_at_most_its_budget(problems, budget):
    row = ctol.falsify(problems / "noe_gentle.json", budget=budget, seed=3)
    assert row["simulations"] == len(row["trace"]) <= budget
    assert row["simulations"] == budget  # nothing falsifies this box: the budget is spent


def test_the_same_seed_makes_the_same_row(problems):
    first = ctol.falsify(problems / "noe_gentle.json", budget=4, seed=11)
    again = ctol.falsify(problems / "noe_gentle.json", budget=4, seed=11)
    other = ctol.falsify(problems / "noe_gentle.json", budget=4, seed=12)
    assert without_time(first) == without_time(again)
    assert other["input"] != first["input"] and other["seed"] == 12


def test_a_dict_is_the_file(problems, monkeypatch):
    path = problems / "noe_box.json"
    document = json.loads(path.read_text())
    by_path = ctol.falsify(path, budget=3)
    assert without_time(ctol.falsify(document, file=path, budget=3)) == without_time(by_path)
    # Without `file`, its scenario path is relative to the current folder and it is "problem".
    monkeypatch.chdir(problems)
    row = ctol.falsify(document, budget=3)
    assert row["property"] == "problem"
    assert without_time(row) == without_time(by_path) | {"property": "problem"}


def test_the_row_is_the_falsify_programs(problems, build_dir, tmp_path):
    program = build_dir / "falsify"
    if not program.exists():
        pytest.skip(f"{program} is not built")
    out = tmp_path / "campaign"
    subprocess.run([str(program), "--problems", "noe_box,noe_gentle", "--controllers",
                    "feedforward_feedback", "--falsifiers", "random", "--repetitions", "1",
                    "--budget", "5", "--out", str(out), "--threads", "1"],
                   check=True, capture_output=True, timeout=600)
    rows = [json.loads(line) for line in (out / "rows.jsonl").read_text().splitlines()]
    searches = {row["property"]: row for row in rows if row.get("kind") == "search"}
    with open(out / "results.csv", newline="") as table:
        csv_rows = {row["property"]: row for row in csv.DictReader(table)}
    assert set(searches) == set(csv_rows) == {"noe_box", "noe_gentle"}
    for name in ("noe_box", "noe_gentle"):
        mine = ctol.falsify(problems / f"{name}.json", method="feedforward_feedback",
                            falsifier="random", budget=5, seed=0)
        program_row = {k: v for k, v in searches[name].items() if k not in ("index", "kind")}
        assert without_time(mine) == without_time(program_row)
        assert float(csv_rows[name]["robustness"]) == mine["robustness"]
        values = csv_rows[name]["input"].strip("[]").split()
        assert [float(v) for v in values] == mine["input"]
    assert searches["noe_box"]["falsified"] and searches["noe_box"]["simulations"] == 1
    assert not searches["noe_gentle"]["falsified"]


def test_a_python_controller_is_falsified(problems):
    made = []

    def factory():
        made.append(PitchPd())
        return made[-1]

    row = ctol.falsify(problems / "noe_box.json", controller=factory, budget=3)
    # Measured: its first input (the same as the paper's controller's) misses the settled-error
    # limit by 10.4 m.
    assert row["controller"] == "factory" and row["falsified"]
    assert row["simulations"] == 1 == len(made) and made[0].calls > 1000
    assert row["verdict"] == "fail" and row["robustness"] < -10.0
    assert row["worst_limit"] == "settled_error.max_total_error_m"
    # The box the paper's controller keeps falls to it at once, an instance or the class.
    gentle = ctol.falsify(problems / "noe_gentle.json", controller=PitchPd(), budget=3)
    assert gentle["controller"] == "PitchPd" and gentle["falsified"]
    assert gentle["simulations"] == 1 and gentle["robustness"] < 0.0
    by_class = ctol.falsify(problems / "noe_gentle.json", controller=PitchPd, budget=3)
    assert without_time(by_class) == without_time(gentle)


class Raises(ctol.Controller):
    exception = ValueError

    def output(self, t, plant):
        raise self.exception("no controls")


class Interrupts(Raises):
    exception = KeyboardInterrupt


def test_a_controller_that_raises_is_falsified_and_an_interrupt_is_raised(problems):
    row = ctol.falsify(problems / "noe_gentle.json", controller=Raises, budget=3)
    assert row["falsified"] and row["simulations"] == 1
    assert row["verdict"] == "controller_error" and row["robustness"] <= -1.0
    assert row["message"].startswith("ValueError: no controls (in output at t = 0 s)")
    with pytest.raises(KeyboardInterrupt):
        ctol.falsify(problems / "noe_gentle.json", controller=Interrupts, budget=3)
    assert not ctol.falsify(problems / "noe_gentle.json", budget=1)["falsified"]


@pytest.mark.parametrize("arguments, error, text", [
    ({"falsifier": "nope"}, ctol.InputError, "unknown falsifier 'nope' (known: "),
    ({"budget": 0}, ctol.InputError, "falsify: budget must be in [1, 2^64), not 0"),
    ({"budget": -3}, ctol.InputError, "falsify: budget must be in [1, 2^64), not -3"),
    ({"budget": True}, TypeError, "falsify: budget must be an int, not bool"),
    ({"budget": 2.0}, TypeError, "falsify: budget must be an int, not float"),
    ({"budget": "3"}, TypeError, "falsify: budget must be an int, not str"),
    ({"seed": -1}, ctol.InputError, "falsify: seed must be in [0, 2^64), not -1"),
    ({"seed": 2**64}, ctol.InputError, "falsify: seed must be in [0, 2^64), not 18446744073709551616"),
    ({"seed": 1.5}, TypeError, "falsify: seed must be an int, not float"),
    ({"method": "feedback_only", "controller": PitchPd}, ctol.InputError,
     "falsify: method and controller given; search one of them"),
    ({"parameters": {}, "controller": PitchPd}, ctol.InputError,
     "parameters are a registered method's; a Python controller has its own"),
    ({"method": "nope"}, ctol.InputError, "unknown controller 'nope'"),
    ({"parameters": {"colour": 1}}, ctol.ParameterError, "parameters.colour"),
    ({"controller": 3}, TypeError, "controller must be a ctol.Controller or a function"),
    ({"file": "mine.json"}, ctol.InputError, "falsify: file names a problem given as a dict"),
])
def test_bad_arguments_raise(problems, arguments, error, text):
    with pytest.raises(error) as raised:
        ctol.falsify(problems / "noe_box.json", **arguments)
    assert text in str(raised.value)


def test_counts_at_their_bounds_and_numpy_integers_pass(problems):
    row = ctol.falsify(problems / "noe_gentle.json", budget=np.int64(1), seed=2**64 - 1)
    assert row["seed"] == 2**64 - 1 and row["simulations"] == 1


@pytest.mark.parametrize("change, path, reason", [
    (lambda d: d.update(colour="red"), "colour", "unknown key"),
    (lambda d: d["inputs"][1].update(max="long"), "inputs[1].max", "must be a number"),
    (lambda d: d["inputs"][0].update(unit="m"), "inputs[0].unit", "unknown key"),
    (lambda d: d.pop("scenario"), "scenario", "missing"),
])
def test_a_bad_problem_dict_raises_naming_its_json_path(problems, change, path, reason):
    document = json.loads((problems / "noe_box.json").read_text())
    change(document)
    with pytest.raises(ctol.InputError) as raised:
        ctol.falsify(copy.deepcopy(document), file=problems / "mine.json", budget=1)
    message = str(raised.value)
    assert message.startswith(f"falsification problem '{problems / 'mine.json'}': {path}: ")
    assert reason in message


def test_a_bad_problem_argument_raises(tmp_path):
    with pytest.raises(ctol.InputError, match="falsification problem"):
        ctol.falsify(tmp_path / "missing.json")
    with pytest.raises(TypeError, match="problem must be a path or a dict, not int"):
        ctol.falsify(3)
    with pytest.raises(TypeError, match="file must be a path"):
        ctol.falsify({}, file=3)


def test_the_registered_falsifiers_are_listed():
    listed = ctol.list_falsifiers()
    names = [entry["name"] for entry in listed]
    assert "random" in names and len(set(names)) == len(names)
    for entry in listed:
        assert set(entry) == {"name", "summary", "parameters", "defaults"}
        assert isinstance(entry["summary"], str) and entry["summary"]
        assert set(entry["parameters"]) == set(entry["defaults"])


def test_the_gil_is_released_while_a_registered_controller_flies(problems):
    ticks = [0]
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks[0] += 1

    counter = threading.Thread(target=count)
    counter.start()
    try:
        time.sleep(0.05)
        before = ticks[0]
        ctol.falsify(problems / "noe_gentle.json", budget=5)
        during = ticks[0] - before
    finally:
        stop.set()
        counter.join()
    assert during > 1000


CHILD = """
    import sys
    import ctol
    print("started", flush=True)
    try:
        ctol.falsify(sys.argv[1], budget=100000)  # nothing falsifies it: hours of simulations
    except KeyboardInterrupt:
        print("KeyboardInterrupt", flush=True)
    else:
        print("finished", flush=True)
"""


def test_ctrl_c_ends_a_search_within_about_a_simulation(problems):
    out, err, returncode, after_signal = interrupt_child(CHILD, str(problems / "noe_gentle.json"))
    assert out == "KeyboardInterrupt\n", err[-2000:]
    assert returncode == 0
    assert after_signal < 3.0, f"{after_signal:.1f} s of CPU after the signal"
