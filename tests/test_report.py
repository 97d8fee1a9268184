#!/usr/bin/env python3
"""scripts/report.py on build folders made up here: a missing section names its make target and
shows no image, the check table is coloured by verdict, and sections made by different commits
are flagged. Standard library only (unittest)."""

import contextlib
import html
import importlib.util
import io
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest
import unittest.mock
import zlib
from pathlib import Path

SOURCE = Path(__file__).resolve().parent.parent
REPORT = SOURCE / "scripts" / "report.py"


def png_bytes():
    def chunk(kind, data):
        return (len(data).to_bytes(4, "big") + kind + data
                + zlib.crc32(kind + data).to_bytes(4, "big"))
    header = (2).to_bytes(4, "big") + (2).to_bytes(4, "big") + bytes([8, 0, 0, 0, 0])
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
            + chunk(b"IDAT", zlib.compress(b"\0\x80\x80\0\x80\x80")) + chunk(b"IEND", b""))


def provenance(commit, dirty=False):
    return {"suite": {"name": "ctol", "version": "0.1.0", "commit": commit, "dirty": dirty},
            "build": {"compiler": "GNU 12.2.0", "build_type": "Release", "flags": "-O3"},
            "libraries": {"sundials": "6.4.1"}, "machine": {"cpu": "x", "cores": 2},
            "date_utc": "2026-01-02T03:04:05Z", "command_line": ["build/fig2"]}


def entry(ident, verdict):
    return {"id": ident, "quantity": ident, "paper": 1.0, "suite": 1.0, "comparison": "relative",
            "tolerance": 0.1, "required": verdict != "known discrepancy",
            "pass": verdict == "pass", "verdict": verdict, "where": "", "why": "because"}


class Report(unittest.TestCase):
    def setUp(self):
        self.scratch = tempfile.TemporaryDirectory(prefix="ctol-report-test-")
        self.build = Path(self.scratch.name) / "build"
        (self.build / "results").mkdir(parents=True)

    def tearDown(self):
        self.scratch.cleanup()

    def write(self, relative, document):
        path = self.build / "results" / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(document), encoding="utf-8")

    def page(self):
        done = subprocess.run([sys.executable, str(REPORT), "--no-run", "--build",
                               str(self.build)], capture_output=True, text=True, check=False)
        self.assertEqual(done.returncode, 0, done.stderr)
        return (self.build / "report" / "index.html").read_text(encoding="utf-8")

    def test_missing_sections_name_their_targets_and_show_no_image(self):
        page = self.page()
        for target in ("figures", "check", "compare", "slips", "envelope", "robustness",
                       "falsify", "scoreboard", "bench"):
            self.assertIn(f"<code>make {target}</code>", page, target)
        self.assertNotIn("<img", page)
        self.assertNotIn("<tbody></tbody>", page)

    def test_figures_present_are_copied_beside_the_page(self):
        (self.build / "figures").mkdir()
        (self.build / "figures" / "fig2.png").write_bytes(png_bytes())
        page = self.page()
        self.assertIn('<img src="figures/fig2.png"', page)
        self.assertTrue((self.build / "report" / "figures" / "fig2.png").exists())
        self.assertIn("<code>make figures</code>", page)  # fig3 and the others are missing

    def test_check_table_is_coloured_by_verdict(self):
        self.write("check.json", {
            "entries": [entry("a", "pass"), entry("b", "known discrepancy"), entry("c", "FAIL")],
            "settings_checked": 3, "settings_differing": 0, "settings_mismatches": [],
            "passed": 1, "known_discrepancies": 1, "required_failures": 1,
            "provenance": provenance("a" * 40)})
        page = self.page()
        for css in ('<tr class="pass">', '<tr class="known">', '<tr class="fail">'):
            self.assertIn(css, page)
        self.assertIn("does not reproduce", page)

    def test_sections_of_different_commits_are_flagged(self):
        for program in ("fig2", "fig5", "fig6"):
            self.write(f"{program}/metrics.json", {"provenance": provenance("a" * 40)})
        self.write("envelope/metrics.json", {"summary": {}, "provenance":
                                             provenance("b" * 40, dirty=True)})
        page = self.page()
        self.assertIn("Sections made by different commits", page)
        self.assertIn("bbbbbbbbbbbb+dirty", page)
        self.assertIn('<span class="flag">made by bbbbbbbbbbbb+dirty</span>', page)
        self.assertIn("aaaaaaaaaaaa", page)

    def test_one_commit_is_not_flagged(self):
        for program in ("fig2", "fig5", "fig6"):
            self.write(f"{program}/metrics.json", {"provenance": provenance("a" * 40)})
        self.assertNotIn("Sections made by different commits", self.page())

    def test_markdown_tables_become_html_tables(self):
        self.write("compare/metrics.json", {"provenance": provenance("a" * 40)})
        (self.build / "results" / "compare" / "table.md").write_text(
            "| method | error (m) |\n|---|---|\n| feedback_only | 10.86 |\n\nA note.\n",
            encoding="utf-8")
        page = self.page()
        self.assertIn("<td>feedback_only</td><td>10.86</td>", page)
        self.assertIn("<p>A note.</p>", page)

    def test_scoreboard_is_shown_once_its_files_exist(self):
        self.assertIn("<code>make scoreboard</code>", self.page())
        self.write("scoreboard/results.json", {"provenance": provenance("c" * 40)})
        (self.build / "results" / "scoreboard" / "table.md").write_text(
            "| method | score |\n|---|---|\n| feedback_only | 3 |\n", encoding="utf-8")
        page = self.page()
        self.assertNotIn("<code>make scoreboard</code>", page)
        self.assertIn("<td>feedback_only</td><td>3</td>", page)
        self.assertIn("scoreboard/results.json", page)  # its provenance row

    def test_falsification_shows_its_settings_and_searches(self):
        self.write("falsification/metrics.json", falsification_metrics())
        section = sections(self.page())["falsification"]
        self.assertIn("The campaign: 2 problems (noe_box, terrain), 2 controllers (feedback_only, "
                      "feedforward_feedback), 1 falsifier (random); 3 repetitions of each search "
                      "from seed 0, each of at most 20 simulations; and each problem that has a "
                      "grid swept over it.", section)
        self.assertIn('<tr class="fail"><td>noe_box</td><td>feedback_only</td><td>random</td>'
                      "<td>3 of 3</td><td>1</td><td>-10.42</td><td>-98.9</td></tr>", section)
        self.assertIn('<tr class="known"><td>terrain</td><td>feedback_only</td><td>random</td>'
                      "<td>1 of 3</td><td>5</td><td>0.02</td><td>-</td></tr>", section)
        self.assertIn('<tr class="pass"><td>terrain</td><td>feedforward_feedback</td>'
                      "<td>random</td><td>0 of 3</td><td>-</td><td>0.1191</td><td>-</td></tr>",
                      section)
        for name in ("falsification_convergence", "falsification_rates"):
            self.assertIn(f"<code>make falsify</code> makes {name}.png", section)

    def test_falsification_missing_names_make_falsify(self):
        section = sections(self.page())["falsification"]
        self.assertIn("<code>make falsify</code> makes falsification/metrics.json", section)
        self.assertNotIn("<img", section)
        (self.build / "figures").mkdir()
        for name in ("falsification_convergence", "falsification_rates"):
            (self.build / "figures" / f"{name}.png").write_bytes(png_bytes())
        section = sections(self.page())["falsification"]
        for name in ("falsification_convergence", "falsification_rates"):
            self.assertIn(f'<img src="figures/{name}.png"', section)

    def test_the_report_never_runs_make_falsify_or_bench(self):
        report, targets = load_report(), []

        def run(command, **_):
            targets.append(command[-1])
            return subprocess.CompletedProcess(command, 0)

        with unittest.mock.patch.object(report.subprocess, "run", run), \
                contextlib.redirect_stdout(io.StringIO()):
            report.Report(self.build, self.build / "report").run_missing()
        self.assertIn("figures", targets)
        self.assertNotIn("falsify", targets)
        self.assertNotIn("bench", targets)

    def test_performance_shows_the_medians(self):
        self.write("bench.json", {
            "context": {"date": "2026-01-02", "host_name": "h", "num_cpus": 2},
            "benchmarks": [
                {"name": "BM_A_mean", "run_name": "BM_A", "run_type": "aggregate",
                 "aggregate_name": "mean", "real_time": 2.0, "cpu_time": 2.0, "time_unit": "ms"},
                {"name": "BM_A_median", "run_name": "BM_A", "run_type": "aggregate",
                 "aggregate_name": "median", "real_time": 1.5, "cpu_time": 1.25,
                 "time_unit": "ms"}]})
        page = self.page()
        self.assertIn("<td><code>BM_A</code></td><td>1.5</td><td>1.25</td>", page)
        self.assertNotIn("<td>2</td>", page)
        self.assertIn("<code>make bench</code>", page)  # the work-precision diagram is missing


# ---- hostile results files ----------------------------------------------------------------------
MARK = '"><script>x</script>'


def load_report():
    spec = importlib.util.spec_from_file_location("ctol_report_under_test", REPORT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.command_output = lambda command: None  # no git or gnuplot per page
    return module


def falsification_group(problem, controller, falsified, median, best, grid=None):
    return {"property": problem, "controller": controller, "falsifier": "random",
            "repetitions": 3, "falsified": falsified, "falsification_rate": falsified / 3,
            "median_simulations": median, "mean_simulations": median,
            "median_best_robustness": best, "grid_lowest_robustness": grid}


def falsification_metrics():
    """A campaign's metrics.json: two problems, one with a grid, the searches by their outcome."""
    problems = [{"name": name, "file": f"scenarios/falsification/{name}.json",
                 "document": {"description": name}, "scenario_document": {}}
                for name in ("noe_box", "terrain")]
    return {"provenance": provenance("a" * 40),
            "settings": {"problems": problems, "falsifiers": ["random"],
                         "controllers": ["feedback_only", "feedforward_feedback"],
                         "repetitions": 3, "first_seed": 0, "budget": 20, "grids": True},
            "summary": {"budget": 20, "repetitions": 3, "groups": [
                falsification_group("noe_box", "feedback_only", 3, 1, -10.42, -98.9),
                falsification_group("terrain", "feedback_only", 1, 5, 0.02),
                falsification_group("terrain", "feedforward_feedback", 0, None, 0.1191)]}}


def percentiles(value):
    return {"p50": value, "p90": 2 * value, "p99": None}


def full_results():
    """A results tree holding every file and every field the report reads (relative path ->
    JSON document, or text for a .md file)."""
    tree = {name: {"provenance": provenance("a" * 40)} for name in (
        "fig2/metrics.json", "fig5/metrics.json", "fig6/metrics.json", "model/metrics.json",
        "gains/metrics.json", "compare/metrics.json", "slips/metrics.json",
        "preview/metrics.json", "scoreboard/results.json", "work_precision.json")}
    check_entries = [entry("fig2_max_total_error", "pass"),
                     entry("fig6_max_total_error", "known discrepancy"),
                     entry("fig6_exact_tracking", "FAIL"), entry("eps", "pass")]
    check_entries[1]["known_discrepancy"] = "the printed curve"
    check_entries[2]["comparison"] = "absolute"
    check_entries[3]["suite"] = None
    tree["check.json"] = {
        "entries": check_entries, "settings_checked": 3, "settings_differing": 1,
        "settings_mismatches": ["fig2.duration_s"], "passed": 2, "known_discrepancies": 1,
        "required_failures": 1, "provenance": provenance("a" * 40)}
    tree["envelope/metrics.json"] = {"provenance": provenance("a" * 40), "summary": {
        "cells": 4,
        "largest_ok_height_m_per_duration": [{"duration_s": 10, "feedback_only": 50.0,
                                              "picard": None}],
        "classes": {"feedback_only": {"ok": 3, "diverged": 1}},
        "inversions": {"picard_converged": 4, "picard_failed": 0}}}
    tree["robustness/metrics.json"] = {"provenance": provenance("a" * 40), "summary": {
        "nominal": {"feedback_only": {"max_total_error_m": 1.5, "class": "ok"}},
        "per_sigma": {"feedback_only": [{"sigma": 0.1, "samples": 8, "fraction_diverged": 0.25,
                                         "max_total_error_m": percentiles(1.0)}]}}}
    tree["turbulence/metrics.json"] = {"provenance": provenance("a" * 40), "summary": {
        "per_intensity": {"feedback_only": [{"intensity": "light", "fraction_diverged": 0.0,
                                             "fraction_beyond_limits": 0.5,
                                             "max_total_error_m": percentiles(2.0)}]}}}
    tree["falsification/metrics.json"] = falsification_metrics()
    tree["bench.json"] = {
        "context": {"date": "2026-01-02", "host_name": "h", "num_cpus": 2, "mhz_per_cpu": 3000,
                    "load_avg": [0.5, 0.25], "library_build_type": "release"},
        "benchmarks": [{"name": "BM_A_median", "run_name": "BM_A", "run_type": "aggregate",
                        "aggregate_name": "median", "real_time": 1.5, "cpu_time": 1.25,
                        "time_unit": "ms"},
                       {"name": "BM_B", "real_time": 3.0, "cpu_time": 2.5, "time_unit": "us"}]}
    for folder in ("compare", "slips", "preview", "scoreboard"):
        tree[f"{folder}/table.md"] = ("| method | error (m) |\n|---|---|\n| feedback_only | 10.86 |"
                                      "\n\nA `note` on feedback_only.\n")
    return tree


FIGURES = ["fig2", "fig3", "fig5", "fig6", "fig7", "compare", "slips", "envelope", "robustness",
           "preview", "turbulence", "falsification_convergence", "falsification_rates",
           "scoreboard", "work_precision"]
SECTION_IDS = ["figures", "check", "compare", "slips", "envelope", "robustness", "preview",
               "turbulence", "falsification", "scoreboard", "performance", "provenance"]


# The object keys that are data (a method, an outcome, a column, a library), not field names.
DATA_KEYS = {"feedback_only", "picard", "ok", "diverged", "picard_converged", "picard_failed",
             "sundials"}


def marked(value):
    """`value` with MARK before every string in it and every key that is data."""
    if isinstance(value, str):
        return MARK + value
    if isinstance(value, list):
        return [marked(v) for v in value]
    if isinstance(value, dict):
        return {(MARK + k if k in DATA_KEYS else k): marked(v) for k, v in value.items()}
    return value


def places(value, path=()):
    """Every (path, value) in a JSON document, the document itself first."""
    yield path, value
    children = value.items() if isinstance(value, dict) else (
        enumerate(value) if isinstance(value, list) else [])
    for key, child in children:
        yield from places(child, path + (key,))


def replaced(document, path, value):
    if not path:
        return value
    copy = json.loads(json.dumps(document))
    target = copy
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return copy


def removed(document, path):
    copy = json.loads(json.dumps(document))
    target = copy
    for key in path[:-1]:
        target = target[key]
    del target[path[-1]]
    return copy


def sections(page):
    """Section id -> its HTML."""
    found = re.findall(r'<section id="([a-z]+)">(.*?)</section>', page, re.S)
    return dict(found)


def write_tree(build, tree):
    """BUILD/results holding `tree` (bytes and text as they are, documents as JSON) only."""
    results = build / "results"
    if results.exists():
        shutil.rmtree(results)
    for relative, content in tree.items():
        path = results / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, str):
            content = content.encode("utf-8")
        path.write_bytes(content if isinstance(content, bytes) else json.dumps(content).encode())


class HostileResults(unittest.TestCase):
    def setUp(self):
        memory = "/dev/shm" if os.path.isdir("/dev/shm") else None  # a thousand pages
        self.scratch = tempfile.TemporaryDirectory(prefix="ctol-report-hostile-", dir=memory)
        self.build = Path(self.scratch.name) / "build"
        self.report = load_report()

    def tearDown(self):
        self.scratch.cleanup()

    def write_tree(self, tree, figure_names=FIGURES):
        write_tree(self.build, tree)
        (self.build / "figures").mkdir(parents=True, exist_ok=True)
        for name in figure_names:
            (self.build / "figures" / f"{name}.png").write_bytes(png_bytes())

    def page_in_process(self):
        with contextlib.redirect_stdout(io.StringIO()), \
                contextlib.redirect_stderr(io.StringIO()) as errors:
            code = self.report.main(["report.py", "--no-run", "--build", str(self.build)])
        return code, errors.getvalue(), (self.build / "report" / "index.html").read_text(
            encoding="utf-8")

    def assert_no_markup(self, page, what):
        self.assertNotIn("<script", page.lower(), what)

    def test_a_complete_tree_shows_every_section_without_a_note(self):
        self.write_tree(full_results())
        code, errors, page = self.page_in_process()
        self.assertEqual((code, errors), (0, ""))
        self.assertNotIn('class="unreadable"', page)
        self.assertNotIn('class="missing"', page)
        self.assertEqual(sorted(sections(page)), sorted(SECTION_IDS))

    def test_the_tree_holds_every_field_the_report_reads(self):
        """Every (file, JSON path) the report asks for, indices as [*], is in full_results():
        so the tests below, which change every value of that tree, reach every field read."""
        asked = set()
        member = self.report.Node.member

        def recording(node, key, *default):
            path = f"{node.path}.{key}" if node.path else key
            asked.add((node.file, re.sub(r"\[\d+\]", "[*]", path)))
            return member(node, key, *default)

        self.report.Node.member = recording
        self.write_tree(full_results())
        self.page_in_process()
        held = set()
        for relative, document in full_results().items():
            for path, _ in places(document) if not isinstance(document, str) else []:
                text = "".join("[*]" if isinstance(k, int) else f".{k}" for k in path)
                held.add((f"results/{relative}", text.lstrip(".")))
        self.assertEqual({a for a in asked if a[0].startswith("results/")} - held, set())

    def test_markup_in_every_string_and_key_is_shown_as_text(self):
        tree = {relative: (MARK + content if isinstance(content, str) else marked(content))
                for relative, content in full_results().items()}
        self.write_tree(tree, FIGURES + ['scoreboard"><script>x'])
        code, errors, page = self.page_in_process()
        self.assertEqual(code, 0, errors)
        self.assert_no_markup(page, "a string or key of a results file")
        self.assertNotIn('class="unreadable"', page)
        for sid, body in sections(page).items():
            self.assertIn("&lt;script&gt;", body, f"section {sid} shows no field of its files")

    def test_text_that_is_not_unicode_gives_a_page(self):
        """A lone surrogate in a JSON string and a file name that is not UTF-8 are shown as
        '?'."""
        tree = full_results()
        tree["check.json"]["entries"][0]["quantity"] = "a \ud800 b"
        self.write_tree(tree, [])
        (self.build / "results" / "scoreboard" / os.fsdecode(b"t\xff.md")).write_text(
            "| a |\n|---|\n| 1 |\n", encoding="utf-8")
        (self.build / "figures" / os.fsdecode(b"scoreboard\xff.png")).write_bytes(png_bytes())
        code, errors, page = self.page_in_process()
        self.assertEqual((code, errors), (0, ""))
        self.assertIn("a ? b", page)
        self.assertIn("<h3>t?.md</h3>", page)
        self.assertIn('<img src="figures/scoreboard%FF.png" alt="scoreboard?"', page)

    def test_every_value_of_every_file_replaced_gives_a_page(self):
        """Each value (the document, each object, list and scalar) replaced by markup, by an
        object, by a number and by null, one at a time: a page, no markup, no traceback."""
        tree = full_results()
        self.write_tree(tree, [])
        for relative, document in tree.items():
            if isinstance(document, str):
                continue
            file = self.build / "results" / relative
            for path, _ in places(document):
                for value in (MARK, {MARK: [MARK]}, 7, None):
                    what = f"{relative} at {list(path)} = {value!r}"
                    file.write_text(json.dumps(replaced(document, path, value)), encoding="utf-8")
                    code, _, page = self.page_in_process()
                    self.assertIn(code, (0, 1), what)
                    self.assert_no_markup(page, what)
                    self.assertEqual(sorted(sections(page)), sorted(SECTION_IDS), what)
            file.write_text(json.dumps(document), encoding="utf-8")


def deep_array(depth):
    return ("[" * depth + "]" * depth).encode()


def corrupt_cases():
    """(what, results file, its contents, sections that show a note, text of the note)."""
    t = full_results()
    robustness, turbulence = t["robustness/metrics.json"], t["turbulence/metrics.json"]
    sigma = ("summary", "per_sigma", "feedback_only", 0)
    intensity = ("summary", "per_intensity", "feedback_only", 0)
    check_sections = {"figures", "check", "verdict"}
    return falsification_cases(t["falsification/metrics.json"]) + [
        ("fraction_diverged a string", "robustness/metrics.json",
         replaced(robustness, sigma + ("fraction_diverged",), "0.25"), {"robustness"},
         "summary.per_sigma.feedback_only[0].fraction_diverged: expected a number, found a string"),
        ("sigma a string", "robustness/metrics.json",
         replaced(robustness, sigma + ("sigma",), "0.1"), {"robustness"},
         "summary.per_sigma.feedback_only[0].sigma: expected a number, found a string"),
        ("turbulence fraction_diverged a string", "turbulence/metrics.json",
         replaced(turbulence, intensity + ("fraction_diverged",), "x"), {"turbulence"},
         "summary.per_intensity.feedback_only[0].fraction_diverged: expected a number"),
        ("envelope without summary", "envelope/metrics.json",
         removed(t["envelope/metrics.json"], ("summary",)), {"envelope"}, "summary: missing"),
        ("robustness without summary", "robustness/metrics.json",
         removed(robustness, ("summary",)), {"robustness"}, "summary: missing"),
        ("turbulence without summary", "turbulence/metrics.json",
         removed(turbulence, ("summary",)), {"turbulence"}, "summary: missing"),
        ("check.json a list", "check.json", [1, 2], check_sections,
         "the top level: expected an object, found a list"),
        ("envelope a list", "envelope/metrics.json", [], {"envelope"},
         "the top level: expected an object, found a list"),
        ("provenance a string", "fig2/metrics.json",
         {"provenance": "made by ctol"}, {"figures"},
         "provenance: expected an object, found a string"),
        ("an int in command_line", "compare/metrics.json",
         replaced(t["compare/metrics.json"], ("provenance", "command_line"),
                  ["build/compare", 3]), {"compare"},
         "provenance.command_line[1]: expected a string, found an integer"),
        ("table.md not UTF-8", "compare/table.md", b"| a |\n|---|\n| \xff |\n", {"compare"},
         "not UTF-8 text"),
        ("scoreboard table.md not UTF-8", "scoreboard/table.md", b"\xfe\xff", {"scoreboard"},
         "not UTF-8 text"),
        ("check.json 100,000 deep", "check.json", deep_array(100000), check_sections,
         "nested too deeply"),
        ("no entries", "check.json", replaced(t["check.json"], ("entries",), []),
         check_sections, "entries: empty"),
        ("check.json cut short", "check.json", b'{"entries": [', check_sections, "not JSON"),
        ("bench real_time a string", "bench.json",
         replaced(t["bench.json"], ("benchmarks", 0, "real_time"), "fast"), {"performance"},
         "benchmarks[0].real_time: expected a number or null, found a string"),
        ("passed a string", "check.json", replaced(t["check.json"], ("passed",), "2"),
         check_sections - {"figures"}, "passed: expected an integer, found a string"),
        ("boundary a string", "envelope/metrics.json",
         replaced(t["envelope/metrics.json"], ("summary", "largest_ok_height_m_per_duration"),
                  "x"), {"envelope"},
         "summary.largest_ok_height_m_per_duration: expected a list, found a string"),
    ]


def falsification_cases(metrics):
    """corrupt_cases() of falsification/metrics.json."""
    file, group = "falsification/metrics.json", ("summary", "groups", 0)
    return [(what, file, contents, {"falsification"}, problem) for what, contents, problem in [
        ("falsification a list", [], "the top level: expected an object, found a list"),
        ("falsification summary a list", replaced(metrics, ("summary",), []),
         "summary: expected an object, found a list"),
        ("falsification without summary", removed(metrics, ("summary",)), "summary: missing"),
        ("falsification without groups", removed(metrics, ("summary", "groups")),
         "summary.groups: missing"),
        ("falsification groups an object", replaced(metrics, ("summary", "groups"), {}),
         "summary.groups: expected a list, found an object"),
        ("falsified a string", replaced(metrics, group + ("falsified",), "3"),
         'summary.groups[0].falsified: expected an integer, found a string, "3"'),
        ("falsified a fraction", replaced(metrics, group + ("falsified",), 2.5),
         "summary.groups[0].falsified: expected an integer, found a number, 2.5"),
        ("a group without its controller", removed(metrics, group + ("controller",)),
         "summary.groups[0].controller: missing"),
        ("median_simulations a string", replaced(metrics, group + ("median_simulations",), "1"),
         "summary.groups[0].median_simulations: expected a number or null, found a string"),
        ("grid_lowest_robustness a list",
         replaced(metrics, group + ("grid_lowest_robustness",), [1]),
         "summary.groups[0].grid_lowest_robustness: expected a number or null, found a list"),
        ("falsification without settings", removed(metrics, ("settings",)), "settings: missing"),
        ("a controller a number", replaced(metrics, ("settings", "controllers", 1), 4),
         "settings.controllers[1]: expected a string, found an integer, 4"),
        ("a problem without its name", removed(metrics, ("settings", "problems", 0, "name")),
         "settings.problems[0].name: missing"),
        ("budget a string", replaced(metrics, ("settings", "budget"), "20"),
         'settings.budget: expected an integer, found a string, "20"'),
        ("grids a number", replaced(metrics, ("settings", "grids"), 1),
         "settings.grids: expected a boolean, found an integer, 1"),
        ("falsification cut short", b'{"summary": {"groups": [', "not JSON"),
    ]]


class CorruptResults(unittest.TestCase):
    """Each corrupt file: the page is written, exit 1, its sections say which file and what is
    wrong in their place, every other section is shown."""

    def test_each_corrupt_file_gives_a_page_with_a_note(self):
        for what, relative, contents, broken, problem in corrupt_cases():
            with self.subTest(what), tempfile.TemporaryDirectory() as scratch:
                build = Path(scratch) / "build"
                write_tree(build, {**full_results(), relative: contents})
                done = subprocess.run([sys.executable, str(REPORT), "--no-run", "--build",
                                       str(build)], capture_output=True, text=True, check=False)
                self.assertEqual(done.returncode, 1, done.stderr)
                self.assertNotIn("Traceback", done.stderr)
                self.assertIn(f"report: error: results/{relative}: ", done.stderr)
                page = (build / "report" / "index.html").read_text(encoding="utf-8")
                header = page.split("<main>")[0]
                shown = {**sections(page), "verdict": header}
                for sid, body in shown.items():
                    if sid in broken:
                        self.assertIn('class="unreadable"', body, sid)
                        self.assertIn(f"<code>results/{relative}</code>", body, sid)
                        self.assertIn(html.escape(problem, quote=True), body, sid)
                    else:
                        self.assertNotIn('class="unreadable"', body, sid)
                self.assertEqual(sorted(sections(page)), sorted(SECTION_IDS))


if __name__ == "__main__":
    unittest.main()
