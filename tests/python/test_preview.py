"""feedforward_feedback_preview's preview and recompute interval have ranges: a value outside
them is a ctol.ParameterError naming the parameter before anything is flown; a case with more
windows than the inversion computes ends as controller_error naming the interval."""

import copy

import pytest

import ctol
from conftest import short_scenario


@pytest.fixture(scope="module")
def short(fig6_dict):
    return ctol.scenario_from_dict(short_scenario(fig6_dict, 2.0), file="fig6_short")


@pytest.mark.parametrize("parameters, name", [
    ({"recompute_interval_s": 1e-30}, "recompute_interval_s"),
    ({"recompute_interval_s": 1e-20}, "recompute_interval_s"),
    ({"recompute_interval_s": 1e-6}, "recompute_interval_s"),
    ({"recompute_interval_s": 9e-4}, "recompute_interval_s"),
    ({"preview_s": 1e-3}, "preview_s"),
])
def test_out_of_range_is_a_parameter_error(short, parameters, name):
    with pytest.raises(ctol.ParameterError) as error:
        ctol.run(short, method="feedforward_feedback_preview", parameters=parameters)
    assert error.value.path == f"parameters.{name}"


def test_more_windows_than_the_limit_is_refused_by_the_design(fig6_dict):
    # A 2000 s manoeuvre (2 s of it flown) at 1 ms: about 2e6 windows.
    document = copy.deepcopy(fig6_dict)
    document["command"]["parameters"]["duration_s"] = 2000.0
    long_noe = ctol.scenario_from_dict(short_scenario(document, 2.0), file="long_noe")
    result = ctol.run(long_noe, method="feedforward_feedback_preview",
                      parameters={"recompute_interval_s": 1e-3})
    assert result.verdict == "controller_error"
    assert result.message.startswith("parameters.recompute_interval_s: ")
    assert "at most 1000000 windows" in result.message
