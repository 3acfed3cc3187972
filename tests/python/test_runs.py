"""softarm.read_metrics / read_reports over a metrics log in the format `softarm train`
writes (libs/report/metrics_log.h; the lines are those tests/report pins), and
softarm.evaluate (the evaluator's suite)."""

import importlib.util

import numpy as np
import pytest

import softarm

LOG = (
    '{"type":"metrics","source":"worker-1","role":"worker","time_ns":1700000000123456789,'
    '"seq":42,"counters":{"env_steps":123456,"episodes":7},"gauges":{"success_rate":0.25,'
    '"env_steps_per_s":1500}}\n'
    '{"type":"eval_report","policy_version":9051,"baseline":false,"time_ns":1700000042000000000,'
    '"updates":8907,"env_steps":300864,"score":98.5,"position_success_rate":1,'
    '"steady_state_mean_mm":0.5,"steady_state_p95_mm":0.75,"steady_state_max_mm":0.8125,'
    '"tracking_mean_mm":0.625,"tracking_max_mm":1.5,"mean_steps_to_reach":24.5,'
    '"meets_paper_bars":true,"is_best":true}\n'
    '{"type":"metrics","source":"learner","role":"learner","time_ns":1700000001000000000,'
    '"seq":3,"counters":{"updates":900},"gauges":{"critic_loss":null}}\n'
)


@pytest.fixture
def log(tmp_path):
    path = tmp_path / "metrics.jsonl"
    path.write_text(LOG)
    return path


def test_metrics_as_columns(log):
    m = softarm.read_metrics(log, as_frame=False)
    assert list(m["source"]) == ["worker-1", "learner"]
    assert list(m["role"]) == ["worker", "learner"]
    assert m["time_ns"].dtype == np.int64 and m["time_ns"][0] == 1700000000123456789
    assert list(m["seq"]) == [42, 3]
    assert m["env_steps"][0] == 123456 and np.isnan(m["env_steps"][1])
    assert np.isnan(m["updates"][0]) and m["updates"][1] == 900
    assert m["env_steps_per_s"][0] == 1500
    assert np.isnan(m["critic_loss"][1])  # null: non-finite in the log


def test_reports_as_columns(log):
    r = softarm.read_reports(log, as_frame=False)
    assert list(r["policy_version"]) == [9051]
    assert r["score"][0] == 98.5 and r["steady_state_max_mm"][0] == 0.8125
    assert r["is_best"].dtype == bool and bool(r["is_best"][0]) and not r["baseline"][0]


def test_dataframes_when_pandas_is_installed(log):
    if importlib.util.find_spec("pandas") is None:
        pytest.skip("pandas is not installed (Debian: python3-pandas); columns tested above")
    df = softarm.read_metrics(log)
    assert list(df["source"]) == ["worker-1", "learner"]
    assert softarm.read_reports(log)["score"].iloc[0] == 98.5


def test_malformed_lines_warn_and_missing_files_raise(tmp_path, log):
    log.write_text(LOG + "this is not json\n")
    with pytest.warns(UserWarning, match="1 malformed lines skipped"):
        m = softarm.read_metrics(log, as_frame=False)
    assert len(m["seq"]) == 2
    with pytest.raises(FileNotFoundError, match="nothing.jsonl"):
        softarm.read_metrics(tmp_path / "nothing.jsonl")
    with pytest.raises(softarm.FileError, match="not a regular file"):
        softarm.read_reports(tmp_path)


def test_evaluate_scores_the_baseline_on_the_evaluators_suite():
    small = {"evaluator.heldout_count": 4, "evaluator.sequence_count": 0,
             "evaluator.workspace_curves": 0, "evaluator.tracking_speeds": 0.5}
    report = softarm.evaluate(baseline=True, preset="paper", overrides=small)
    assert report["position_success_rate"] == 1.0
    assert report["steady_state_max_mm"] < 0.01
    assert len(report["tasks"]["name"]) >= 4 + 2
    assert report["baseline"]
