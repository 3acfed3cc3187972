"""docs/python.md runs: every ```python block, in order, in one namespace, in a folder
holding the files the tutorial names (arm.conf, best.pb, runs/default/metrics.jsonl)."""

import os
import pathlib
import re

import numpy as np
import pytest

from test_runs import LOG

DOC = pathlib.Path(__file__).resolve().parents[2] / "docs" / "python.md"


def blocks():
    return re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)


def test_the_tutorial_has_its_sections():
    assert len(blocks()) >= 6


def test_the_tutorial_runs(cpp_policy, tmp_path, monkeypatch, capsys):
    policy = cpp_policy(seed=4)
    work = tmp_path / "work"
    (work / "runs" / "default").mkdir(parents=True)
    (work / "best.pb").write_bytes(policy.read_bytes())
    (work / "arm.conf").write_text("arm.chamber_radius_mm = 21\n")
    (work / "runs" / "default" / "metrics.jsonl").write_text(LOG)
    monkeypatch.chdir(work)
    namespace = {}
    for i, code in enumerate(blocks()):
        try:
            exec(compile(code, f"{DOC.name} block {i + 1}", "exec"), namespace)
        except Exception as e:  # name the block that broke
            pytest.fail(f"docs/python.md block {i + 1} raised {type(e).__name__}: {e}")
    out = capsys.readouterr().out
    # The CEM loop improved on its first iteration.
    scores = [float(m) for m in re.findall(r"iteration \d+: best (-?[\d.]+)", out)]
    assert len(scores) >= 10 and max(scores[-3:]) > scores[0]
    assert namespace["trace"]["lengths"].shape == (200, 6)
    assert namespace["batch"]["lengths"].shape == (10, 6)
