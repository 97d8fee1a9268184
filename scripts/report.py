#!/usr/bin/env python3
"""`make report`: every figure, table and verdict of the suite on one page, build/report/index.html.

Runs the make target of each section whose results are missing (not `make bench`, which takes
long and wants an idle machine), then writes the page with its images beside it. With --no-run it
runs nothing and shows what is present; a section whose results are missing names the target
that makes them. The page needs no network and prints well. docs/report.md describes it.

Python 3 standard library only: the page is text assembled from JSON and Markdown tables the
programs wrote, so it needs no compiler and rebuilds in well under a second.
"""

import argparse
import collections
import datetime
import html
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path
from urllib.parse import quote

SOURCE = Path(__file__).resolve().parent.parent

# The paper's figures: (figure, results file whose numbers belong to it, or None).
PAPER_FIGURES = [
    ("fig2", "fig2/metrics.json"),
    ("fig3", None),  # the run of Fig 2
    ("fig5", "fig5/metrics.json"),
    ("fig6", "fig6/metrics.json"),
    ("fig7", None),  # the run of Fig 6
]

# Each section: what it needs on disk (under results/ or figures/) and the target that makes it.
SECTIONS = [
    # id, title, make target, results files, figures
    ("figures", "The paper's figures", "figures",
     ["fig2/metrics.json", "fig5/metrics.json", "fig6/metrics.json"],
     [name for name, _ in PAPER_FIGURES]),
    ("check", "Every published number (make check)", "check",
     ["check.json", "model/metrics.json", "gains/metrics.json"], []),
    ("compare", "Method comparison", "compare", ["compare/metrics.json", "compare/table.md"],
     ["compare"]),
    ("slips", "The printed equations", "slips", ["slips/metrics.json", "slips/table.md"],
     ["slips"]),
    ("envelope", "Tracking envelope", "envelope", ["envelope/metrics.json"], ["envelope"]),
    ("robustness", "Robustness to model mismatch", "robustness", ["robustness/metrics.json"],
     ["robustness"]),
    ("preview", "Preview-limited inversion", "preview", ["preview/metrics.json", "preview/table.md"],
     ["preview"]),
    ("turbulence", "Turbulence", "turbulence", ["turbulence/metrics.json"], ["turbulence"]),
    ("falsification", "Falsification", "falsify", ["falsification/metrics.json"],
     ["falsification_convergence", "falsification_rates"]),
    ("scoreboard", "Scoreboard", "scoreboard", ["scoreboard/results.json"], ["scoreboard"]),
    ("performance", "Performance", "bench", ["bench.json"], ["work_precision"]),
]
# Targets the report runs itself when their results are missing; the others it only names (among
# them bench and falsify, which take minutes).
RUN_BY_REPORT = {"figures", "check", "compare", "slips", "envelope", "robustness", "scoreboard"}


# ---- text into HTML: the one place ------------------------------------------------------------
class Markup(str):
    """Text that is HTML already: what `markup` and `join` return. Any other value that enters the
    page goes through `escape`."""


def escape(value):
    """`value` as HTML text; a character UTF-8 cannot hold (a lone surrogate from a JSON escape
    or a file name that is not UTF-8) becomes '?'."""
    if isinstance(value, Markup):
        return value
    text = str(value).encode("utf-8", "replace").decode("utf-8")
    return Markup(html.escape(text, quote=True))


def markup(template, *values):
    """The report's own markup `template` with each `{}` replaced by a value, escaped unless it
    is Markup."""
    return Markup(template.format(*(escape(v) for v in values)))


def link(file_name):
    """A file name as a relative URL (a name that is not UTF-8 keeps its bytes)."""
    return quote(file_name, errors="surrogateescape")


def join(parts, between="\n"):
    return Markup(between.join(escape(p) for p in parts))


def number(value, digits=6):
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)):
        return f"{value:.{digits}g}"
    return str(value)


# ---- reading results files: every value by the type it must have -------------------------------
class ReportInputError(Exception):
    """A file the report cannot read: the file, the JSON path in it (None: the file as a whole,
    "": its top level) and what is wrong there."""

    def __init__(self, file, path, problem):
        self.file, self.path, self.problem = str(file), path, problem
        super().__init__(f"{self.file}: {self.where()}{problem}")

    def where(self):
        return "" if self.path is None else f"{self.path or 'the top level'}: "


TEXT, NUMBER, INTEGER, BOOLEAN = "a string", "a number", "an integer", "a boolean"
LIST, OBJECT = "a list", "an object"
SCALAR, NUMBER_OR_NULL, BOOLEAN_OR_NULL = "a string, a number or a boolean", "a number or null", \
    "a boolean or null"
ACCEPTS = {TEXT: {TEXT}, NUMBER: {NUMBER, INTEGER}, INTEGER: {INTEGER}, BOOLEAN: {BOOLEAN},
           LIST: {LIST}, OBJECT: {OBJECT}, SCALAR: {TEXT, NUMBER, INTEGER, BOOLEAN},
           NUMBER_OR_NULL: {NUMBER, INTEGER, "null"}, BOOLEAN_OR_NULL: {BOOLEAN, "null"}}
REQUIRED = object()


def kind_of(value):
    if value is None:
        return "null"
    if isinstance(value, bool):
        return BOOLEAN
    if isinstance(value, int):
        return INTEGER if abs(value) < 2.0 ** 1023 else "an integer beyond a double's range"
    return {float: NUMBER, str: TEXT, list: LIST, dict: OBJECT}[type(value)]


class Node:
    """A JSON value of a file and where it is (the file, the JSON path): each read names the
    type it expects and raises ReportInputError, naming both, when the value is not of it."""

    def __init__(self, value, file, path="", absent=False):
        self.value, self.file, self.path, self.absent = value, file, path, absent

    def error(self, problem):
        return ReportInputError(self.file, self.path, problem)

    def expect(self, kind):
        """The value: a Node for an object, a list of Nodes for a list."""
        found = kind_of(self.value)
        if found not in ACCEPTS[kind]:
            raise self.error(f"expected {kind}, found {found}{self.shown()}")
        if kind == LIST:
            return [Node(v, self.file, f"{self.path}[{i}]") for i, v in enumerate(self.value)]
        return self if kind == OBJECT else self.value

    def shown(self):
        """", VALUE" for a string or a number, shortened; "" for anything else."""
        if kind_of(self.value) not in (TEXT, NUMBER, INTEGER):
            return ""
        text = json.dumps(self.value)
        return f", {text if len(text) <= 40 else text[:37] + '...'}"

    def member(self, key, default=REQUIRED):
        """The member `key`; a Node of `default`, marked absent, when there is none."""
        members = self.expect(OBJECT).value
        path = f"{self.path}.{key}" if self.path else key
        if key in members:
            return Node(members[key], self.file, path)
        if default is REQUIRED:
            raise ReportInputError(self.file, path, "missing")
        return Node(default, self.file, path, absent=True)

    def get(self, key, kind, default=REQUIRED):
        """The member `key` as `kind`; `default` when it is absent (an error without one)."""
        node = self.member(key, default)
        if node.absent and (default is None or kind not in (LIST, OBJECT)):
            return default
        return node.expect(kind)

    def items(self):
        return [(key, self.member(key)) for key in self.expect(OBJECT).value]


def load_json(path, name):
    """The JSON file at `path` as a Node (None when there is none); `name` is how notes call it."""
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        return None
    except OSError as error:
        raise ReportInputError(name, None, f"cannot be read ({error.strerror})") from None
    try:
        return Node(json.loads(data.decode("utf-8")), name)
    except UnicodeDecodeError as error:
        raise ReportInputError(name, None, f"not UTF-8 text (byte {error.start})") from None
    except RecursionError:
        raise ReportInputError(name, None, "nested too deeply to read") from None
    except json.JSONDecodeError as error:
        raise ReportInputError(name, None, f"not JSON ({error.msg} at line {error.lineno} "
                                           f"column {error.colno})") from None
    except ValueError as error:
        raise ReportInputError(name, None, f"not JSON ({error})") from None


def load_text(path, name):
    """The UTF-8 text file at `path` (None when there is none)."""
    try:
        return Path(path).read_bytes().decode("utf-8")
    except FileNotFoundError:
        return None
    except OSError as error:
        raise ReportInputError(name, None, f"cannot be read ({error.strerror})") from None
    except UnicodeDecodeError as error:
        raise ReportInputError(name, None, f"not UTF-8 text (byte {error.start})") from None


def command_output(command):
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=20, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


Provenance = collections.namedtuple(
    "Provenance", "version commit dirty compiler build_type flags cpu cores date libraries "
                  "command_line")


def read_provenance(document):
    """The `provenance` block of a results file, or None when it has none."""
    block = document.get("provenance", OBJECT, None)
    if block is None:
        return None
    suite, build = block.get("suite", OBJECT, {}), block.get("build", OBJECT, {})
    machine = block.get("machine", OBJECT, {})
    return Provenance(
        version=suite.get("version", TEXT, "?"), commit=suite.get("commit", TEXT, "unknown"),
        dirty=suite.get("dirty", BOOLEAN_OR_NULL, None),
        compiler=build.get("compiler", TEXT, "?"), build_type=build.get("build_type", TEXT, ""),
        flags=build.get("flags", TEXT, "?"), cpu=machine.get("cpu", TEXT, "?"),
        cores=machine.get("cores", SCALAR, "?"), date=block.get("date_utc", TEXT, "?"),
        libraries=[(k, v.expect(SCALAR)) for k, v in block.get("libraries", OBJECT, {}).items()],
        command_line=[a.expect(TEXT) for a in block.get("command_line", LIST, [])])


class Report:
    def __init__(self, build, out):
        self.build = Path(build)
        self.results = self.build / "results"
        self.figures = self.build / "figures"
        self.out = Path(out)
        # (section id, file, Provenance, None when not recorded, or the ReportInputError)
        self.blocks = []
        self.failed_runs = {}  # make target -> exit code
        self.unreadable = []  # the ReportInputError messages, each once
        self.documents = {}  # results file -> its Node, None or ReportInputError

    # ---- what is on disk ------------------------------------------------------------------
    def missing(self, section):
        _, _, _, files, figures = section
        gone = [f for f in files if not (self.results / f).exists()]
        gone += [f"{name}.png" for name in figures if not (self.figures / f"{name}.png").exists()]
        return gone

    def run_missing(self):
        """Runs `make TARGET` for each section the report makes whose results are missing."""
        env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS")}
        for section in SECTIONS:
            sid, _, target, _, _ = section
            if sid not in RUN_BY_REPORT or not self.missing(section):
                continue
            print(f"report: {sid}: results missing, running make {target}", flush=True)
            started = time.monotonic()
            done = subprocess.run(["make", "-C", str(SOURCE), f"BUILD={self.build}", target],
                                  env=env, check=False)
            print(f"report: make {target}: exit {done.returncode}, "
                  f"{time.monotonic() - started:.0f} s", flush=True)
            if done.returncode != 0:
                self.failed_runs[target] = done.returncode

    def read_json(self, relative):
        """results/RELATIVE as a Node, None when absent; ReportInputError when unreadable. Read
        once: every section that reads the file sees the same."""
        if relative not in self.documents:
            try:
                self.documents[relative] = load_json(self.results / relative, f"results/{relative}")
            except ReportInputError as error:
                self.documents[relative] = error
        if isinstance(self.documents[relative], ReportInputError):
            raise self.documents[relative]
        return self.documents[relative]

    def read_text(self, relative):
        return load_text(self.results / relative, f"results/{relative}")

    def provenance_of(self, sid, relative):
        try:
            document = self.read_json(relative)
            block = read_provenance(document) if document is not None else None
        except ReportInputError as error:
            self.blocks.append((sid, relative, error))
            raise
        self.blocks.append((sid, relative, block))
        return block

    # ---- pieces of the page ---------------------------------------------------------------
    def guard(self, write, *args):
        """write(*args), or in its place the note of the file it cannot read."""
        try:
            return write(*args)
        except ReportInputError as error:
            return self.unreadable_note(error)

    def unreadable_note(self, error):
        if str(error) not in self.unreadable:
            self.unreadable.append(str(error))
        return markup('<p class="unreadable">Not shown: <code>{}</code> cannot be read: {}{}.</p>',
                      error.file, error.where(), error.problem)

    def image(self, name, alt):
        """The figure copied beside the page (its SVG too, linked), or None when missing."""
        png = self.figures / f"{name}.png"
        if not png.exists():
            return None
        (self.out / "figures").mkdir(parents=True, exist_ok=True)
        shutil.copyfile(png, self.out / "figures" / png.name)
        tag = markup('<img src="figures/{}" alt="{}" loading="eager">', link(png.name), alt)
        svg = self.figures / f"{name}.svg"
        if svg.exists():
            shutil.copyfile(svg, self.out / "figures" / svg.name)
            tag = markup('<a href="figures/{}">{}</a>', link(svg.name), tag)
        return tag

    def missing_note(self, target, what):
        return markup('<p class="missing">Not made yet: <code>make {}</code> makes {}.</p>',
                      target, what)

    def provenance_line(self, sid, files):
        blocks, notes = [], []
        for relative in files:
            if (self.results / relative).exists():
                try:
                    blocks.append(self.provenance_of(sid, relative))
                except ReportInputError as error:
                    notes.append(self.unreadable_note(error))
        known = [b for b in blocks if b]
        if not known:
            line = markup('<p class="prov">Provenance: not recorded in these results.</p>')
            return join(([line] if blocks else []) + notes)
        commits = sorted({commit_label(b) for b in known})
        dates = sorted(b.date for b in known)
        when = dates[0] if dates[0] == dates[-1] else f"{dates[0]} to {dates[-1]}"
        line = markup('<p class="prov" data-section="{}">Made by ctol {} at {}, {} '
                      '(<a href="#provenance">provenance</a>).</p>', sid, known[0].version,
                      join((markup("<code>{}</code>", c) for c in commits), ", "), when)
        return join([line] + notes)


def commit_label(block):
    commit = block.commit if block else "unknown"
    label = commit[:12] if re.fullmatch(r"[0-9a-f]{40}", commit) else commit
    if block and block.dirty is True:
        label += "+dirty"
    return label


def gp_caption(name):
    """The figure's caption: the first comment line of its gnuplot script."""
    for folder in ("paper_figures", "bench"):
        script = SOURCE / folder / f"{name}.gp"
        if script.exists():
            first = script.read_text(encoding="utf-8").splitlines()[0]
            return first.lstrip("# ").strip()
    return name


def html_table(header, rows, classes=None, caption=None):
    """A table of cells (escaped unless Markup); never an empty one (the caller shows a
    sentence instead)."""
    assert rows, "a table without rows"
    head = join((markup("<th>{}</th>", h) for h in header), "")
    body = []
    for i, row in enumerate(rows):
        css = markup(' class="{}"', classes[i]) if classes and classes[i] else ""
        cells = join((markup("<td>{}</td>", cell) for cell in row), "")
        body.append(markup("<tr{}>{}</tr>", css, cells))
    cap = markup("<caption>{}</caption>", caption) if caption else ""
    return markup('<div class="scroll"><table>{}<thead><tr>{}</tr></thead><tbody>{}</tbody>'
                  "</table></div>", cap, head, join(body, ""))


def markdown_to_html(text):
    """The Markdown the programs write: pipe tables and paragraphs, `code` inline."""
    out, paragraph, table = [], [], []

    def inline(s):
        return Markup(re.sub(r"`([^`]+)`", r"<code>\1</code>", escape(s)))

    def flush():
        if paragraph:
            out.append(markup("<p>{}</p>", inline(" ".join(paragraph))))
            paragraph.clear()
        if table:
            cells = [[c.strip() for c in line.strip().strip("|").split("|")] for line in table]
            body = [r for r in cells[1:] if not all(re.fullmatch(r":?-+:?", c) for c in r)]
            if body:
                out.append(html_table(cells[0], [[inline(c) for c in r] for r in body]))
            table.clear()

    for line in text.splitlines():
        if line.strip().startswith("|"):
            if paragraph:
                flush()
            table.append(line)
        elif not line.strip():
            flush()
        else:
            if table:
                flush()
            paragraph.append(line.strip())
    flush()
    return join(out)


def describe_tolerance(comparison, tolerance):
    if comparison == "relative":
        return f"{100 * tolerance:g} %"
    if comparison == "absolute":
        return f"±{tolerance:g}"
    if comparison == "sign":
        return "same sign"
    return f"≥ {tolerance:g}"


VERDICT_CLASS = {"pass": "pass", "known discrepancy": "known", "FAIL": "fail"}
CheckEntry = collections.namedtuple(
    "CheckEntry", "id quantity paper suite comparison tolerance verdict reason")


def check_entries(check):
    """check.json's entries (an error when it lists none)."""
    entries = check.member("entries")
    if not entries.expect(LIST):
        raise entries.error("empty, no published number to show")
    return [CheckEntry(id=e.get("id", TEXT), quantity=e.get("quantity", TEXT),
                       paper=e.get("paper", NUMBER_OR_NULL), suite=e.get("suite", NUMBER_OR_NULL),
                       comparison=e.get("comparison", TEXT), tolerance=e.get("tolerance", NUMBER),
                       verdict=e.get("verdict", TEXT),
                       reason=e.get("known_discrepancy", TEXT, "") or e.get("why", TEXT, ""))
            for e in entries.expect(LIST)]


def check_rows(entries):
    rows, classes = [], []
    for e in entries:
        rows.append([markup("<code>{}</code><br><small>{}</small>", e.id, e.quantity),
                     number(e.paper), number(e.suite),
                     describe_tolerance(e.comparison, e.tolerance),
                     markup('<span class="verdict">{}</span>', e.verdict),
                     markup("<small>{}</small>", e.reason)])
        classes.append(VERDICT_CLASS.get(e.verdict, "fail"))
    return rows, classes


Tally = collections.namedtuple(
    "Tally", "passed known_discrepancies required_failures settings_checked settings_differing "
             "settings_mismatches")


def check_tally(check):
    return Tally(*(check.get(key, INTEGER) for key in Tally._fields[:-1]),
                 [m.expect(TEXT) for m in check.get("settings_mismatches", LIST, [])])


# ---- the sections -----------------------------------------------------------------------------
CHECK_HEADER = ["quantity", "paper", "reproduced", "tolerance", "verdict",
                "why / known discrepancy"]


def figure_entries(r):
    """check.json's entries by the results file of their number; None without check.json."""
    check = r.read_json("check.json")
    if check is None:
        return None
    paper = load_json(SOURCE / "paper_figures" / "paper_values.json",
                      "paper_figures/paper_values.json")
    file_of = {e.get("id", TEXT): e.get("suite", OBJECT).get("file", TEXT)
               for e in (paper.get("entries", LIST) if paper else [])}
    by_file = {}
    for e in check_entries(check):
        by_file.setdefault(file_of.get(e.id), []).append(e)
    return by_file


def figure_numbers(r, results_file, by_file):
    if results_file is None:
        return markup('<p class="note">The same run as the figure before; its numbers are '
                      "listed there.</p>")
    if by_file is None:
        return r.missing_note(
            "check", "the reproduced values beside the published ones (check.json)")
    if not by_file.get(results_file):
        return markup('<p class="note">The paper prints no number for this figure: its curves '
                      "are compared by eye.</p>")
    rows, classes = check_rows(by_file[results_file])
    return html_table(CHECK_HEADER, rows, classes)


def section_figures(r):
    parts = [r.provenance_line("figures", ["fig2/metrics.json", "fig5/metrics.json",
                                           "fig6/metrics.json"])]
    try:
        by_file = figure_entries(r)
    except ReportInputError as error:  # the figures are shown, without their numbers
        parts.append(r.unreadable_note(error))
        by_file = False
    for name, results_file in PAPER_FIGURES:
        caption = gp_caption(name)
        image = r.image(name, caption)
        parts.append(markup('<figure id="{}" class="paper-figure">\n{}\n'
                            "<figcaption>{}</figcaption>", name,
                            image or r.missing_note("figures", f"{name}.png"), caption))
        if by_file is not False:
            parts.append(figure_numbers(r, results_file, by_file))
        parts.append(markup("</figure>"))
    return join(parts)


def section_check(r):
    check = r.read_json("check.json")
    if check is None:
        return r.missing_note("check", "check.json")
    tally, entries = check_tally(check), check_entries(check)
    parts = [r.provenance_line("check", ["check.json", "model/metrics.json",
                                         "gains/metrics.json"])]
    parts.append(markup(
        '<p class="tally"><span class="pass">{} passed</span> '
        '<span class="known">{} known discrepancies</span> '
        '<span class="fail">{} required failures</span>; {} of {} settings as the paper ran '
        "them.</p>", tally.passed, tally.known_discrepancies, tally.required_failures,
        tally.settings_checked - tally.settings_differing, tally.settings_checked))
    rows, classes = check_rows(entries)
    parts.append(html_table(CHECK_HEADER, rows, classes))
    for line in tally.settings_mismatches:
        parts.append(markup('<p class="fail">setting {}: not the paper\'s setting</p>', line))
    parts.append(markup('<p class="note">A known discrepancy is explained in '
                        "<code>paper_figures/paper_values.json</code> and does not fail "
                        "<code>make check</code>.</p>"))
    return join(parts)


def section_markdown(r, sid, target, figure):
    parts = [r.provenance_line(sid, [f"{sid}/metrics.json"])]
    image = r.image(figure, gp_caption(figure))
    parts.append(markup("<figure>{}<figcaption>{}</figcaption></figure>",
                        image or r.missing_note(target, f"{figure}.png"), gp_caption(figure)))
    parts.append(r.guard(markdown_file, r, f"{sid}/table.md", target))
    return join(parts)


def markdown_file(r, relative, target):
    text = r.read_text(relative)
    return r.missing_note(target, relative) if text is None else markdown_to_html(text)


def study_section(r, sid, tables, target=None, figures=None, settings=None):
    """A study's provenance line, settings(its metrics.json's settings) when given, figures
    (default: the one named as the study) and tables(summary); `target` makes them (default: the
    study's id). Where the settings or the summary cannot be read, the note stands in their
    place."""
    target, figures = target or sid, figures or [sid]
    metrics = r.read_json(f"{sid}/metrics.json")
    if metrics is not None:
        metrics.expect(OBJECT)  # a file that is no object: the note is the whole section
    parts = [r.provenance_line(sid, [f"{sid}/metrics.json"])]
    if metrics is not None and settings:
        parts.append(r.guard(lambda: settings(metrics.get("settings", OBJECT))))
    for name in figures:
        image = r.image(name, gp_caption(name))
        parts.append(markup("<figure>{}<figcaption>{}</figcaption></figure>",
                            image or r.missing_note(target, f"{name}.png"), gp_caption(name)))
    if metrics is None:
        parts.append(r.missing_note(target, f"{sid}/metrics.json"))
    else:
        parts.append(r.guard(lambda: tables(metrics.get("summary", OBJECT))))
    return join(parts)


def envelope_tables(summary):
    parts = []
    boundary = summary.get("largest_ok_height_m_per_duration", LIST, [])
    if boundary:
        columns = [k for k, _ in boundary[0].items() if k != "duration_s"]
        rows = [[number(b.get("duration_s", NUMBER), 4)]
                + [number(b.get(c, NUMBER_OR_NULL, None), 4) for c in columns] for b in boundary]
        parts.append(html_table(["duration T (s)"] + columns, rows,
                                caption="The boundary: the largest height H (m) each method "
                                        "tracks at each duration (- where none)"))
    classes = {method: {k: v.expect(INTEGER) for k, v in counts.items()}
               for method, counts in summary.get("classes", OBJECT, {}).items()}
    if classes:
        kinds = sorted({k for c in classes.values() for k in c})
        rows = [[method] + [counts.get(k, 0) for k in kinds] for method, counts in classes.items()]
        parts.append(html_table(["method"] + kinds, rows, caption="Cells by outcome, of "
                                f"{summary.get('cells', SCALAR, '?')}"))
    inversions = summary.get("inversions", OBJECT, {}).items()
    if inversions:
        rows = [[k.replace("_", " "), v.expect(SCALAR)] for k, v in inversions]
        parts.append(html_table(["stable inversion", "cells"], rows))
    return join(parts)


def percentile_cells(entry):
    p = entry.get("max_total_error_m", OBJECT)
    return [number(p.get(name, NUMBER_OR_NULL, None), 4) for name in ("p50", "p90", "p99")]


def robustness_tables(summary):
    rows = []
    per_sigma = summary.get("per_sigma", OBJECT, {})
    for method, nominal in summary.get("nominal", OBJECT, {}).items():
        rows.append([method, "0 (nominal)",
                     number(nominal.get("max_total_error_m", NUMBER_OR_NULL, None), 4), "", "",
                     nominal.get("class", TEXT)])
        for s in per_sigma.get(method, LIST, []):
            rows.append([method, f"{100 * s.get('sigma', NUMBER):g} %"] + percentile_cells(s)
                        + [f"{100 * s.get('fraction_diverged', NUMBER):.1f} % diverged of "
                           f"{s.get('samples', SCALAR)}"])
    if not rows:
        return Markup()
    return html_table(["method", "sigma", "p50 (m)", "p90 (m)", "p99 (m)", "outcome"], rows,
                      caption="Max total error: percentiles over the samples")


def turbulence_tables(summary):
    rows = []
    for method, per_intensity in summary.get("per_intensity", OBJECT, {}).items():
        for s in per_intensity.expect(LIST):
            rows.append([method, s.get("intensity", SCALAR)] + percentile_cells(s)
                        + [f"{100 * s.get('fraction_diverged', NUMBER):.1f} %",
                           f"{100 * s.get('fraction_beyond_limits', NUMBER):.1f} %"])
    if not rows:
        return Markup()
    return html_table(["method", "turbulence", "p50 (m)", "p90 (m)", "p99 (m)", "diverged",
                       "controls beyond limits"], rows,
                      caption="Max total error: percentiles over the realisations")


def counted(names, one, many):
    """"3 controllers (a, b, c)", "no controllers"."""
    if not names:
        return f"no {many}"
    return f"{len(names)} {one if len(names) == 1 else many} ({', '.join(names)})"


def falsification_settings(settings):
    """The campaign in a sentence: its problems, controllers, falsifiers, repetitions, budget."""
    problems = [p.get("name", TEXT) for p in settings.get("problems", LIST)]
    controllers = [c.expect(TEXT) for c in settings.get("controllers", LIST)]
    falsifiers = [f.expect(TEXT) for f in settings.get("falsifiers", LIST)]
    first_seed = settings.get("first_seed", INTEGER, None)
    seeds = "" if first_seed is None else f" from seed {first_seed}"
    grids = {True: "; and each problem that has a grid swept over it", False: "; no grid swept",
             None: ""}[settings.get("grids", BOOLEAN, None)]
    return markup('<p class="note">The campaign: {}, {}, {}; {} repetitions of each search{}, '
                  "each of at most {} simulations{}.</p>",
                  counted(problems, "problem", "problems"),
                  counted(controllers, "controller", "controllers"),
                  counted(falsifiers, "falsifier", "falsifiers"),
                  settings.get("repetitions", INTEGER), seeds, settings.get("budget", INTEGER),
                  grids)


def falsified_class(falsified, repetitions):
    """Red where every repetition falsified, amber where some did, green where none did."""
    if repetitions <= 0:
        return ""
    return "pass" if falsified == 0 else ("fail" if falsified >= repetitions else "known")


def falsification_tables(summary):
    rows, classes = [], []
    for g in summary.get("groups", LIST):
        falsified, repetitions = g.get("falsified", INTEGER), g.get("repetitions", INTEGER)
        rows.append([g.get("property", TEXT), g.get("controller", TEXT), g.get("falsifier", TEXT),
                     f"{falsified} of {repetitions}",
                     number(g.get("median_simulations", NUMBER_OR_NULL), 4),
                     number(g.get("median_best_robustness", NUMBER_OR_NULL), 4),
                     number(g.get("grid_lowest_robustness", NUMBER_OR_NULL, None), 4)])
        classes.append(falsified_class(falsified, repetitions))
    if not rows:
        return markup('<p class="note">The summary holds no search.</p>')
    return html_table(["problem", "controller", "falsifier", "falsified",
                       "median simulations to falsify", "median best robustness",
                       "grid's lowest robustness"], rows, classes,
                      caption="The searches, by problem, controller and falsifier: the "
                              "repetitions that found a falsifying input (red: all, amber: "
                              "some, green: none), the median simulations to the first one, "
                              "the median of the best robustness found (below 0: the "
                              "specification is violated) and the lowest on the problem's grid "
                              "(- where none)")


def section_scoreboard(r):
    folder = r.results / "scoreboard"
    if not folder.is_dir():
        return r.missing_note("scoreboard", "the scoreboard (results/scoreboard/)")
    parts = []
    files = sorted(p for p in folder.rglob("*") if p.is_file())
    jsons = [str(p.relative_to(r.results)) for p in files if p.suffix == ".json"]
    parts.append(r.provenance_line("scoreboard", jsons))
    for name in sorted({p.stem for p in r.figures.glob("scoreboard*.png")}):
        parts.append(markup("<figure>{}<figcaption>{}</figcaption></figure>", r.image(name, name),
                            name))
    for p in files:
        if p.suffix == ".md":
            parts.append(markup("<h3>{}</h3>", p.relative_to(folder)))
            parts.append(r.guard(markdown_file, r, str(p.relative_to(r.results)), "scoreboard"))
    if len(parts) == 1:
        rows = [[markup("<code>{}</code>", p.relative_to(r.results))] for p in files]
        parts.append(html_table(["results file"], rows) if rows else
                     r.missing_note("scoreboard", "the scoreboard's files"))
    return join(parts)


def bench_rows(bench):
    rows = []
    for b in bench.get("benchmarks", LIST, []):
        aggregate = b.get("aggregate_name", TEXT, None)
        if b.get("run_type", TEXT, None) == "aggregate" and aggregate != "median":
            continue
        name = b.get("run_name", TEXT, None) or b.get("name", TEXT)
        rows.append([markup("<code>{}</code>", name),
                     number(b.get("real_time", NUMBER_OR_NULL, None), 4),
                     number(b.get("cpu_time", NUMBER_OR_NULL, None), 4),
                     b.get("time_unit", TEXT, "ns"), aggregate or "single run"])
    return rows


def timing_context(bench):
    context = bench.get("context", OBJECT, {})
    load = ", ".join(number(x.expect(NUMBER), 3) for x in context.get("load_avg", LIST, []))
    return markup('<p class="prov">Timed {} on {}: {} CPUs at {} MHz, load {}, library build '
                  "{}.</p>", context.get("date", TEXT, "?"), context.get("host_name", TEXT, "?"),
                  context.get("num_cpus", SCALAR, "?"), context.get("mhz_per_cpu", SCALAR, "?"),
                  load or "?", context.get("library_build_type", TEXT, "?"))


def section_performance(r):
    bench = r.read_json("bench.json")
    if bench is None:
        return r.missing_note(
            "bench", "the timings (results/bench.json) and the work-precision diagram")
    parts = [r.provenance_line("performance", ["work_precision.json"]), timing_context(bench)]
    rows = bench_rows(bench)
    if rows:
        parts.append(html_table(["benchmark", "wall", "CPU", "unit", "statistic"], rows))
    image = r.image("work_precision", gp_caption("work_precision"))
    parts.append(markup("<figure>{}<figcaption>{}</figcaption></figure>",
                        image or r.missing_note("bench", "work_precision.png"),
                        gp_caption("work_precision")))
    return join(parts)


# ---- provenance -------------------------------------------------------------------------------
def cpu_model():
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except (OSError, UnicodeDecodeError):
        pass
    return "unknown"


def this_page_rows(argv):
    head = command_output(["git", "-C", str(SOURCE), "rev-parse", "HEAD"]) or "unknown"
    status = command_output(["git", "-C", str(SOURCE), "status", "--porcelain"])
    if head != "unknown" and status:
        head += " (uncommitted changes)"
    gnuplot = command_output(["gnuplot", "--version"]) or "not found"
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    return [["date (UTC)", now],
            ["source tree", markup("<code>{}</code>", head)],
            ["gnuplot (the figures)", gnuplot],
            ["python", sys.version.split()[0]],
            ["CPU", f"{cpu_model()}, {os.cpu_count()} hardware threads"],
            ["command line", markup("<code>{}</code>", shlex.join(argv))]]


def majority_commit(blocks):
    labels = [commit_label(b) for _, _, b in blocks if isinstance(b, Provenance)]
    return max(set(labels), key=labels.count) if labels else None


def provenance_row(sid, relative, block, reference):
    """The provenance table's row of one results file, and its class."""
    code = markup("<code>{}</code>", relative)
    if isinstance(block, ReportInputError):
        return [sid, code, "unreadable", "", "", "", block.where() + block.problem], "fail"
    if not block:
        return [sid, code, "not recorded", "", "", "", ""], "known"
    label = commit_label(block)
    differs = markup(" <strong>differs</strong>") if label != reference else ""
    return ([sid, code, markup("<code>{}</code>{}", label, differs),
             f"{block.version}, {block.compiler} {block.build_type}",
             f"{block.cpu} ({block.cores})", block.date,
             markup("<code>{}</code>", shlex.join(block.command_line))],
            "fail" if label != reference else "")


def section_provenance(r, argv):
    parts = [html_table(["this page", ""], this_page_rows(argv))]
    reference = majority_commit(r.blocks)
    rows, classes, seen = [], [], set()
    libraries = {}
    for sid, relative, block in r.blocks:
        if relative in seen:
            continue
        seen.add(relative)
        row, css = provenance_row(sid, relative, block, reference)
        rows.append(row)
        classes.append(css)
        if isinstance(block, Provenance):
            libs = ", ".join(f"{k} {v}" for k, v in block.libraries)
            libraries.setdefault(libs, []).append(relative)
    if rows:
        parts.append(html_table(["section", "results file", "commit", "suite, compiler",
                                 "CPU (threads)", "date (UTC)", "command line"], rows, classes))
    else:
        parts.append(markup('<p class="missing">No results yet: the sections above name the '
                            "targets that make them.</p>"))
    flags = {b.flags for _, _, b in r.blocks if isinstance(b, Provenance)}
    extra = [[libs, ", ".join(files)] for libs, files in libraries.items()]
    extra += [[markup("flags <code>{}</code>", f), ""] for f in sorted(flags)]
    if extra:
        parts.append(html_table(["libraries and flags", "results files"], extra))
    return join(parts)


def section_badges(r):
    """Per section, the commits that made it when they are not the page's majority commit."""
    reference = majority_commit(r.blocks)
    badges = {}
    for sid, _, block in r.blocks:
        if isinstance(block, Provenance) and commit_label(block) != reference:
            badges.setdefault(sid, set()).add(commit_label(block))
    return reference, badges


# ---- the page ---------------------------------------------------------------------------------
CSS = """
:root { --pass: #d9f2d9; --known: #fff1c2; --fail: #f8d0d0; --ink: #1d1d1f; --line: #d0d0d6; }
* { box-sizing: border-box; }
body { font: 15px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif;
       color: var(--ink); margin: 0 auto; max-width: 1180px; padding: 1.2rem 1.5rem 3rem; }
h1 { font-size: 1.6rem; margin: 0.2rem 0 0.4rem; }
h2 { font-size: 1.3rem; border-bottom: 2px solid var(--line); padding-bottom: 0.2rem;
     margin-top: 2.4rem; }
h3 { font-size: 1.05rem; }
code { font: 0.88em ui-monospace, "DejaVu Sans Mono", monospace; overflow-wrap: break-word; }
nav ol { columns: 2; padding-left: 1.4rem; margin: 0.4rem 0; }
a { color: #0b57d0; }
figure { margin: 1.2rem 0; }
figure img { max-width: 100%; height: auto; border: 1px solid var(--line); display: block; }
figcaption { font-size: 0.92rem; color: #444; margin-top: 0.3rem; }
.scroll { overflow-x: auto; margin: 0.6rem 0 1rem; }
table { border-collapse: collapse; font-size: 0.86rem; min-width: 40%; }
caption { text-align: left; font-weight: 600; padding: 0.2rem 0; }
th, td { border: 1px solid var(--line); padding: 0.25rem 0.5rem; text-align: left;
         vertical-align: top; }
thead th { background: #eef0f4; }
tr.pass td, span.pass { background: var(--pass); }
tr.known td, span.known { background: var(--known); }
tr.fail td, span.fail, p.fail { background: var(--fail); }
.tally span { padding: 0.1rem 0.5rem; border-radius: 3px; margin-right: 0.3rem; }
.verdict { font-weight: 600; white-space: nowrap; }
.missing { background: #f1f1f4; border-left: 4px solid #888; padding: 0.5rem 0.8rem; }
.unreadable { background: var(--fail); border-left: 4px solid #b00; padding: 0.5rem 0.8rem; }
.prov { font-size: 0.85rem; color: #555; }
.flag { background: var(--fail); padding: 0.1rem 0.4rem; border-radius: 3px; font-size: 0.8rem;
        font-weight: normal; }
.note { font-size: 0.9rem; color: #444; }
.banner { background: var(--fail); padding: 0.6rem 0.9rem; border-radius: 4px; }
@media print {
  body { max-width: none; padding: 0; font-size: 10.5pt; }
  nav, .noprint { display: none; }
  a { color: inherit; text-decoration: none; }
  h2 { break-after: avoid; }
  figure, table, tr { break-inside: avoid; }
  .scroll { overflow: visible; }
  * { -webkit-print-color-adjust: exact; print-color-adjust: exact; }
}
"""


def verdict_summary(r):
    check = r.read_json("check.json")
    if check is None:
        return markup("<p>The verdict: <code>make check</code> has not run yet.</p>")
    tally, entries = check_tally(check), check_entries(check)
    state = "fail" if tally.required_failures else "pass"
    return markup('<p class="tally">The verdict: <span class="{}">{}</span> {} of {} published '
                  "numbers pass, {} are known discrepancies, {} required failures "
                  '(<a href="#check">the table</a>).</p>', state,
                  "reproduces" if state == "pass" else "does not reproduce", tally.passed,
                  len(entries), tally.known_discrepancies, tally.required_failures)


def commits_banner(reference, badges):
    if not badges:
        return None
    sections = join((markup('<a href="#{}">{}</a> from {}', sid, sid,
                            join((markup("<code>{}</code>", c) for c in sorted(cs)), ", "))
                     for sid, cs in badges.items()), "; ")
    return markup('<p class="banner">Sections made by different commits: most results are from '
                  "<code>{}</code>; {}.</p>", reference, sections)


RENDERERS = {"figures": section_figures, "check": section_check,
             "compare": lambda r: section_markdown(r, "compare", "compare", "compare"),
             "slips": lambda r: section_markdown(r, "slips", "slips", "slips"),
             "envelope": lambda r: study_section(r, "envelope", envelope_tables),
             "robustness": lambda r: study_section(r, "robustness", robustness_tables),
             "preview": lambda r: section_markdown(r, "preview", "preview", "preview"),
             "turbulence": lambda r: study_section(r, "turbulence", turbulence_tables),
             "falsification": lambda r: study_section(
                 r, "falsification", falsification_tables, target="falsify",
                 figures=["falsification_convergence", "falsification_rates"],
                 settings=falsification_settings),
             "scoreboard": section_scoreboard, "performance": section_performance}


def render(r, argv):
    # Each section in its own guard: one whose file cannot be read shows that in its place.
    bodies = {sid: r.guard(RENDERERS[sid], r) for sid, *_ in SECTIONS}
    reference, badges = section_badges(r)
    toc = join((markup('<li><a href="#{}">{}</a></li>', sid, title)
                for sid, title, *_ in SECTIONS), "")
    out = [markup('<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
                  '<meta name="viewport" content="width=device-width, initial-scale=1">'
                  "<title>ctol report</title><style>{}</style></head><body>", Markup(CSS)),
           markup("<header><h1>Aggressive longitudinal aircraft trajectory tracking: the "
                  "report</h1>"),
           markup("<p>Al-Hiddabi and McClamroch's figures reproduced by the suite, every "
                  "published number against the reproduced one, the method comparison, the "
                  "studies and the timings, each with what made it.</p>"),
           r.guard(verdict_summary, r)]
    banner = commits_banner(reference, badges)
    if banner:
        out.append(banner)
    out.append(markup('<nav><ol>{}<li><a href="#provenance">Provenance</a></li></ol></nav>'
                      "</header><main>", toc))
    for sid, title, *_ in SECTIONS:
        flag = (markup(' <span class="flag">made by {}</span>', ", ".join(sorted(badges[sid])))
                if sid in badges else "")
        out.append(markup('<section id="{}"><h2>{}{}</h2>\n{}</section>', sid, title, flag,
                          bodies[sid]))
    out.append(markup('<section id="provenance"><h2>Provenance</h2>\n{}</section></main></body>'
                      "</html>\n", section_provenance(r, argv)))
    return join(out)


def write_page(report, argv):
    if (report.out / "figures").exists():
        shutil.rmtree(report.out / "figures")  # no image of an earlier page stays
    report.out.mkdir(parents=True, exist_ok=True)
    page = render(report, argv)
    (report.out / "index.html.tmp").write_text(page, encoding="utf-8")
    os.replace(report.out / "index.html.tmp", report.out / "index.html")


def main(argv):
    parser = argparse.ArgumentParser(
        prog="report.py", description="Write build/report/index.html: every figure, table and "
        "verdict of the suite on one page, with the provenance of each section.")
    parser.add_argument("--build", default="build", help="the build folder (default: build)")
    parser.add_argument("--out", help="folder of the page (default: BUILD/report)")
    parser.add_argument("--no-run", action="store_true",
                        help="run no make target: show the results present, name the missing")
    args = parser.parse_args(argv[1:])
    build = Path(args.build).resolve()
    report = Report(build, Path(args.out).resolve() if args.out else build / "report")
    started = time.monotonic()
    if not args.no_run:
        report.run_missing()
    write_page(report, argv)
    for section in SECTIONS:
        gone = report.missing(section)
        if gone:
            print(f"report: {section[0]}: missing {', '.join(gone)} (make {section[2]})")
    print(f"report: wrote {report.out / 'index.html'} in {time.monotonic() - started:.1f} s")
    for problem in report.unreadable:
        print(f"report: error: {problem}", file=sys.stderr)
    if report.failed_runs:
        failed = ", ".join(f"make {t} (exit {c})" for t, c in report.failed_runs.items())
        print(f"report: error: {failed} failed; the page shows what it left", file=sys.stderr)
    return 1 if report.failed_runs or report.unreadable else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
