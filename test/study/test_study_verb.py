"""`flexaxis study --quick --out DIR` end to end: every file, valid content, progress on stderr."""

from __future__ import annotations

import re
import struct

from flexaxis_sim.study.claims import CLAIM_EVALUATORS, VERDICTS
from flexaxis_sim.study.report import parse_claims_table

FIGURES = ("fig04_jerk_period_uncertainty", "fig07_shaper_robustness", "fig09_jerk_vs_a", "fig10_zvd_vs_a",
           "fig11_law_comparison", "fig12_cycle_time", "fig_eq2_eq4_smooth_laws", "fig_band_frontier")


def _png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG file"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_the_verb_exits_cleanly_and_reports_the_verdicts(study_run):
    assert study_run.returncode == 0, study_run.stderr
    assert f"{len(CLAIM_EVALUATORS)} claims" in study_run.stdout
    assert sum(line.strip().startswith(VERDICTS) for line in study_run.stdout.splitlines()) == len(CLAIM_EVALUATORS)


def test_every_file_is_written(study_run):
    names = {p.name for p in study_run.out.iterdir()}
    assert {"study.json", "claims.md", "study.md"} <= names
    for fig in FIGURES:
        width, height = _png_size((study_run.out / f"{fig}.png").read_bytes())
        assert width >= 600 and height >= 300, fig


def test_study_md_embeds_every_figure_and_links_the_tables(study_run):
    text = (study_run.out / "study.md").read_text(encoding="utf-8")
    embedded = set(re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", text))
    assert embedded == {f"{fig}.png" for fig in FIGURES}
    assert "(claims.md)" in text and "(study.json)" in text
    assert "% of bang-bang" in text and "filter ratio" in text


def test_study_json_is_strict_json_with_every_section(study_run):
    numbers = study_run.numbers  # raises on NaN/Infinity
    for key in ("scenario", "design_sweep", "shaper_robustness", "period_uncertainty", "band_robustness",
                "cycle_times", "smooth_laws", "claims", "figures"):
        assert key in numbers
    assert numbers["run"]["quick"] is True
    assert {f["name"] for f in numbers["figures"]} == set(FIGURES)


def test_claims_md_has_one_row_per_claim_and_json_agrees(study_run):
    rows = parse_claims_table(study_run.claims_md)
    stored = {c["key"]: c for c in study_run.numbers["claims"]}
    assert len(rows) == len(CLAIM_EVALUATORS) == len(stored)
    for row in rows:
        assert row["verdict"] in VERDICTS
        assert stored[row["id"]]["verdict"] == row["verdict"]
        assert row["why"] and row["our figure (with normalisation)"]


def test_progress_lines_on_stderr(study_run):
    done = [line for line in study_run.stderr.splitlines() if line.startswith("study: ") and " done in " in line]
    stages = {line.split(" done in ")[0].rsplit(" ", 1)[0] for line in done}
    assert len(stages) >= 7, study_run.stderr
    for line in done:
        count = re.search(r" (\d+)/(\d+) done in ", line)
        assert count and count.group(1) == count.group(2) and int(count.group(2)) > 0, line


def test_default_output_directory_is_timestamped_under_runs():
    import argparse
    import time

    from flexaxis_sim.verbs import study

    stamp = time.mktime((2026, 3, 4, 5, 6, 7, 0, 0, -1))
    assert str(study.default_out_dir(stamp)) == "runs/study-20260304-050607"
    parser = argparse.ArgumentParser()
    study.add_arguments(parser)
    args = parser.parse_args([])
    assert args.out is None and args.quick is False
    assert study.DESCRIPTION
