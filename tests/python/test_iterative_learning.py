"""iterative_learning from Python: it is listed with its parameters, a run flies its trials on
the scenario's plant and reports the last one (below the paper's error on Fig 6), trial 0 is the
paper's feedforward_feedback run, and a bad parameter is a ctol.ParameterError naming it."""

import pytest

import ctol


@pytest.fixture(scope="module")
def fig6(fig6_dict):
    return ctol.scenario_from_dict(fig6_dict, file="fig6")


def test_listed_with_its_parameters():
    methods = {m["name"]: m for m in ctol.list_methods()}
    assert "iterative_learning" in methods
    defaults = methods["iterative_learning"]["defaults"]
    assert defaults["trials"] == 10
    assert defaults["start"] == "stable_inversion"
    for name in ("q_cutoff_hz", "input_weight", "input_norm_weight"):
        assert name in methods["iterative_learning"]["parameters"]


def test_the_last_trial_is_below_the_papers_error(fig6):
    paper = ctol.run(fig6, method="feedforward_feedback")
    trial0 = ctol.run(fig6, method="iterative_learning", parameters={"trials": 0})
    learned = ctol.run(fig6, method="iterative_learning", parameters={"trials": 2})
    assert trial0.metrics["max_total_error_m"] == paper.metrics["max_total_error_m"]
    assert learned.metrics["max_total_error_m"] < 0.8 * paper.metrics["max_total_error_m"]


def test_a_bad_parameter_is_named(fig6):
    with pytest.raises(ctol.ParameterError) as error:
        ctol.run(fig6, method="iterative_learning", parameters={"start": "nowhere"})
    assert error.value.path == "parameters.start"
