"""The report of ``pipeflow reproduce`` (``report.md`` and ``report.html``).

Checked against the paper itself (``/work/shared/paper/lin-tsai-1997.md``, or the
file named by ``PIPEFLOW_PAPER``) and against independent numbers:

* no unfilled name anywhere (the issue's examples: "std BASE_STD, seed BASE_SEED",
  "over a `duration` s record");
* the statements of §4 numbered and ordered as the paper makes them, each quoted
  word for word from the paper beside its verdicts;
* every verdict explained by one sentence with numbers;
* the headline states the assumed initial disturbance, the disturbance up to which
  the peak-moment statement holds, and how the verdicts change with the inertia and
  the disturbance; the verdicts of the inertia variant agree with a separate run
  with that inertia;
* the critical-speed verdict agrees with the continuum critical speed of
  Gregory & Païdoussis (``tests/analytic.py``: 21.62 m/s with the exact I,
  21.20 m/s thin-walled, against the paper's 21.2 m/s);
* the figures regenerated in this run are listed, and only those;
* the closed-loop section says that the numerical modes are barely damped under
  the paper's scheme, near 445 Hz (measured in the issue that asked for it: about
  −0.47 /s at 22 m/s, x/L = 0.5, Q*/W = 6, close to the 500 Hz Nyquist frequency
  of Δt = 1 ms);
* a new section is one entry of ``report.SECTIONS``.
"""

from __future__ import annotations

import os
import re
import warnings
from pathlib import Path

import analytic
import pytest
from pipeflow import paper
from pipeflow.paper import registry, report
from pipeflow.paper.reproduce import SENSITIVITY_TIPS, reproduce, select_figures
from pipeflow.paper.claims import CRITICAL_SPEED_PAPER, CRITICAL_SPEED_TOLERANCE, STATEMENTS

PAPER = Path(os.environ.get("PIPEFLOW_PAPER", "/work/shared/paper/lin-tsai-1997.md"))

#: What an unfilled name looks like: a constant's name, a backquoted name, a format field,
#: a Python repr or a missing value.
PLACEHOLDERS = {
    "constant name": re.compile(r"\b[A-Z][A-Z0-9]*_[A-Z0-9_]+\b"),
    "backquoted name": re.compile(r"`[^`]*`"),
    "format field": re.compile(r"[{}]"),
    "Python repr": re.compile(r"<[a-z_.]+ object|\bCase\(|\bSimulation\(|\bNone\b"),
    "missing number": re.compile(r"\b(nan|NaN|inf)\b"),
}


def _placeholders(text: str) -> list[str]:
    return [f"{kind}: {m.group(0)!r}" for kind, rx in PLACEHOLDERS.items() for m in rx.finditer(text)]


def _normalise(text: str) -> str:
    """Paper text without its figure captions (they interrupt the running text at page breaks),
    without LaTeX markup, and with single spaces."""
    text = re.sub(r"^Figure \d+\. .*$", "", text, flags=re.M)
    text = text.replace("\\cdot ", "·").replace("\\cdot", "·").replace("$", "")
    return re.sub(r"\s+", " ", text)


@pytest.fixture(scope="module")
def paper_text():
    if not PAPER.exists():
        pytest.skip(f"the paper's text is not at {PAPER} (set PIPEFLOW_PAPER)")
    return _normalise(PAPER.read_text(encoding="utf-8"))


def _reproduce(out, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the run diagnostics of the paper's scheme are tested elsewhere
        return reproduce(out, progress=False, **kwargs)


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    md = _reproduce(out).read_text(encoding="utf-8")
    return out, md, (out / "report.html").read_text(encoding="utf-8")


def _block(md: str, heading: str) -> str:
    """The text of section `heading` (up to the next section)."""
    start = md.index(f"## {heading}")
    end = md.find("\n## ", start + 1)
    return md[start:end if end > 0 else None]


# --------------------------------------------------------------------------------------
# no placeholders
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("text", ["Fig 10: white noise, std BASE_STD, seed BASE_SEED.",
                                  "Welch spectra over a `duration` s record.", "J = {cost:.4g}", "J = nan"])
def test_placeholder_detector_finds_the_unfilled_names_of_the_old_captions(text):
    assert _placeholders(text)


def test_report_has_no_unfilled_name(full):
    _, md, html = full
    body = re.sub(r"!\[[^\]]*\]\([^)]*\)", "", md)  # image links name files, e.g. fig2.png
    assert not _placeholders(body), _placeholders(body)[:10]
    text = re.sub(r"<style>.*?</style>|<[^>]+>", " ", html, flags=re.S)
    assert not _placeholders(text), _placeholders(text)[:10]


# --------------------------------------------------------------------------------------
# statements: the paper's order and words
# --------------------------------------------------------------------------------------


def test_statement_quotes_are_the_papers_words_in_the_papers_order(paper_text):
    position = -1
    for st in STATEMENTS:
        fragments = [f.strip() for f in st.quote.split("…")]
        for fragment in fragments:
            found = paper_text.find(fragment, position + 1)
            assert found > position, f"({st.number}) {fragment!r} not found after the previous statement"
            position = found
    assert [st.number for st in STATEMENTS] == list(range(1, len(STATEMENTS) + 1))


def test_report_numbers_and_quotes_every_statement_in_the_papers_order(full):
    _, md, _ = full
    section = _block(md, "Statements of §4")
    numbers = [int(n) for n in re.findall(r"^- \*\*\((\d+)\)\*\*", section, flags=re.M)]
    assert numbers == [st.number for st in STATEMENTS]
    for st in STATEMENTS:
        assert f"“{st.quote}”" in section


def test_every_verdict_is_explained_by_one_sentence_with_numbers(full):
    _, md, _ = full
    section = _block(md, "Statements of §4")
    verdicts = re.findall(r"^  - \*\*(reproduced|NOT reproduced)\*\* \[[^\]]+\]: (.*?) Criterion:", section, flags=re.M)
    n_checks = sum(len(st.ids) for st in STATEMENTS)
    assert len(verdicts) == n_checks
    for _, why in verdicts:
        assert re.search(r"\d", why), why
        assert why.endswith("."), why
        assert not re.search(r"[.;:] [A-Z][a-z]", why[:-1]), f"more than one sentence: {why}"
    headline = md.split("\n\n")[1]
    n = sum(v == "reproduced" for v, _ in verdicts)
    assert f"({n} of {n_checks} checks)" in headline


def test_critical_speed_verdict_agrees_with_the_continuum(full, tmp_path):
    """Gregory–Païdoussis continuum (tests/analytic.py) with the paper's data: 21.62 m/s for the exact I,
    21.20 m/s thin-walled; the verdict of statement (1) follows the paper's 21.2 m/s to its last digit."""
    data = dict(youngs_modulus=2.5217e8, length=0.6858, outer_diameter=9.525e-3, wall_thickness=1.5875e-3,
                pipe_density=852.59, fluid_density=1000.0)
    expect = {}
    for inertia, kind in (("exact", "annulus"), ("thin_wall", "thin")):
        v = analytic.pipe_critical_flow_speed(**data, inertia=kind)["v_cr"]
        expect[inertia] = abs(v - CRITICAL_SPEED_PAPER) <= CRITICAL_SPEED_TOLERANCE
    assert expect == {"exact": False, "thin_wall": True}
    _, md, _ = full
    first = _block(md, "Statements of §4").split("- **(2)**")[0]
    assert ("**reproduced**" in first) == expect["exact"] and ("**NOT reproduced**" in first) != expect["exact"]
    thin = _reproduce(tmp_path, only="fig10", inertia="thin_wall").read_text(encoding="utf-8")
    first = _block(thin, "Statements of §4").split("- **(2)**")[0]
    assert ("**NOT reproduced**" not in first) == expect["thin_wall"]


# --------------------------------------------------------------------------------------
# the headline and the sensitivity
# --------------------------------------------------------------------------------------


def test_headline_states_the_assumed_disturbance_and_the_sensitivity(full):
    _, md, _ = full
    headline = "\n\n".join(md.split("\n\n")[1:3])
    assert f"{paper.INITIAL_TIP * 1e3:g} mm" in headline and "assumption" in headline
    # the peak-moment statement (9) holds up to 60 mm: the scan 20…100 mm passes 0.04 N·m between 60 and 70 mm
    assert re.search(r"\(9\)[^;]*only up to an initial tip of 60 mm", headline)
    assert "thin_wall I" in headline
    for tip in SENSITIVITY_TIPS:
        assert f"initial tip of {tip * 1e3:g} mm" in headline


def test_inertia_variant_verdicts_agree_with_a_run_with_that_inertia(full, tmp_path):
    """The thin-wall verdicts that the exact run's sensitivity section reports are those of a
    separate ``reproduce --inertia thin_wall`` of the same figures."""
    _, md, _ = full
    section = _block(md, "Sensitivity")
    variant = section.split("**With the thin_wall I")[1].split("\n- **With")[0]
    changed = {int(n): v for n, v in re.findall(r"\((\d+)\) \*\*(reproduced|NOT reproduced)\*\*", variant)}
    thin = _reproduce(tmp_path, only="fig2,fig3,fig6,fig8,fig9", inertia="thin_wall", extras=False)
    statements = _block(thin.read_text(encoding="utf-8"), "Statements of §4")
    verdict_of = {}
    for chunk in re.split(r"^- \*\*\(", statements, flags=re.M)[1:]:
        number = int(chunk.split(")")[0])
        verdicts = re.findall(r"\*\*(reproduced|NOT reproduced)\*\*", chunk)
        if verdicts:
            verdict_of[number] = "reproduced" if all(v == "reproduced" for v in verdicts) else "NOT reproduced"
    assert changed, "the thin-wall I changes no verdict"
    for number, verdict in changed.items():
        assert verdict_of[number] == verdict, (number, verdict, verdict_of)


# --------------------------------------------------------------------------------------
# figures regenerated in this run
# --------------------------------------------------------------------------------------


def test_report_lists_exactly_the_figures_regenerated_in_this_run(tmp_path):
    stale = b"an earlier run's figure"
    for name in paper.FIGURES:
        (tmp_path / f"{name}.png").write_bytes(stale)
    md = _reproduce(tmp_path, only="fig2,fig10").read_text(encoding="utf-8")
    regenerated = {p.name for p in tmp_path.glob("*.png") if p.read_bytes() != stale}
    assert regenerated == {"fig2.png", "fig10.png"}
    listed = re.search(r"Figures regenerated in this run: ([^.]*(?:\.png[^.]*)*)\.", md).group(1)
    assert {s.strip() for s in listed.split(",")} == regenerated
    not_run = re.search(r"Figures not run \([^)]*\): ([^.]*)\.", md).group(1)
    assert {s.strip() for s in not_run.split(",")} == set(paper.FIGURES) - {"fig2", "fig10"}


# --------------------------------------------------------------------------------------
# closed-loop modes
# --------------------------------------------------------------------------------------


def test_report_says_the_numerical_closed_loop_modes_are_barely_damped_near_445_hz(full):
    _, md, _ = full
    section = _block(md, "Closed-loop modes")
    sentence = re.search(r"Under the paper's scheme the numerical closed-loop modes are barely damped in (\d+) of "
                         r"the (\d+) controlled cases[^.]*?\|μ\| = ([\d.]+) per[^;]*?near (\d+) Hz", section)
    assert sentence, section[-800:]
    barely, cases, mu, f = sentence.groups()
    assert int(cases) == len(paper.FIG6_LOCATIONS) - 1 + len(paper.FIG8_WEIGHTS)  # x/L = 0.5, Q*/W = 6 counted once
    assert int(barely) >= 1
    assert 0.999 < float(mu) < 1.0
    assert 400 <= int(f) <= 500  # the issue: near 445 Hz, below the 500 Hz Nyquist frequency of Δt = 1 ms


# --------------------------------------------------------------------------------------
# structure
# --------------------------------------------------------------------------------------


def test_a_new_section_is_one_entry_of_the_section_list(tmp_path, monkeypatch):
    def beyond(data):
        return [report._Heading(2, "Beyond the paper: a test section"),
                report._Para((f"{len(data.figures)} figures were run.",))]

    sections = list(report.SECTIONS)
    at = [s.name for s in sections].index("assumptions")
    monkeypatch.setattr(report, "SECTIONS", [*sections[:at], report.Section("test", beyond), *sections[at:]])
    md = _reproduce(tmp_path, only="fig10").read_text(encoding="utf-8")
    assert "## Beyond the paper: a test section\n\n1 figures were run." in md
    assert md.index("a test section") < md.index("## Assumptions")


def test_report_has_the_gravity_map_and_a_controlled_hanging_pipe(full):
    # beyond the paper: the β–u map for γ = −10, 0, 10, 100 (u_cr at γ = 0, β = 0.5 is the
    # Gregory–Païdoussis 9.322 of tests/analytic.py) and the hanging pipe under control
    out, md, _ = full
    block = _block(md, "Beyond the paper: gravity")
    assert (out / "gravity_map.png").exists() and "gravity_map.png" in block
    row = next(line for line in block.splitlines() if line.startswith("| 0 |"))
    u05 = float(row.split("|")[4])
    assert abs(u05 - analytic.critical_flow_velocity(0.5)[0]) <= 1e-3 * u05
    amps = [float(x) for x in re.findall(r"is ([0-9.e+-]+) m uncontrolled and ([0-9.e+-]+) m under", block)[0]]
    assert amps[1] < 0.01 * amps[0]
    assert not _placeholders(block)


def test_the_figures_section_captions_every_figure_written(full):
    """Every figure of the run, the paper's and those beyond it, is shown with its caption."""
    out, md, _ = full
    section = _block(md, "Figures")
    for png in sorted(out.glob("*.png")):
        name = png.stem
        part = section.split(f"### {name}\n", 1)
        assert len(part) == 2, name
        caption = part[1].strip().split("\n\n")[0]
        assert caption == registry.CAPTIONS[name] and f"![{name}]({png.name})" in part[1].split("\n### ")[0]


def test_only_accepts_every_figure_reproduce_writes(full):
    out, _, _ = full
    written = sorted(p.stem for p in out.glob("*.png"))
    assert {"bifurcation", "controllers", "gravity_map"} <= set(written)
    assert sorted(select_figures(",".join(written))) == written
    assert sorted(select_figures(None)) == written


def test_statements_are_cited_by_their_numbers_and_their_numbers_tabulated(full):
    _, md, _ = full
    # no claim letter such as "(g)" beside the statement numbers (1)–(12), no raw dump of keys
    assert not re.search(r"\((?:a6|g10|lc|vcr|[a-h])\)", md)
    assert "numbers: " not in md
    section = _block(md, "Statements of §4")
    table = [line for line in section.splitlines() if line.startswith("| (")]
    assert {int(re.match(r"\| \((\d+)\)", line).group(1)) for line in table} == {st.number for st in STATEMENTS}


def test_statement_7_states_each_peak_moment_once(full):
    _, md, _ = full
    item = _block(md, "Statements of §4").split("- **(7)**")[1].split("\n- **(8)**")[0]
    sentence = item.split("\n  - ", 1)[1].split("\n\n")[0]
    moments = re.search(r"the peak \|F\| of the first 0\.1 s goes ([^N]*) N·m", sentence).group(1).split(" → ")
    assert len(moments) == 5
    for m in moments:
        assert sentence.count(m) == 1, m
