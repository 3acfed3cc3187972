"""A run's metrics log (RUN_DIR/metrics.jsonl) as columns, or pandas DataFrames."""

import warnings

from . import _core


def _frame(columns, as_frame):
    if as_frame is False:
        return columns
    try:
        import pandas
    except ImportError:
        if as_frame:
            raise
        return columns
    return pandas.DataFrame(columns)


def _read(path, key, as_frame):
    log = _core._read_metrics_log(str(path))
    if log["malformed_lines"]:
        warnings.warn(f"{path}: {log['malformed_lines']} malformed lines skipped "
                      f"(first: {log['first_error']})", stacklevel=3)
    return _frame(log[key], as_frame)


def read_metrics(path, as_frame=None):
    """The metrics snapshots of a run's log, one row per snapshot.

    Columns: time_ns, seq, source, role, then one float column per counter and gauge
    (NaN where a snapshot lacks it). A pandas DataFrame when pandas is installed (or
    as_frame=True), else a dict of numpy arrays (as_frame=False forces the dict).
    Missing file: FileNotFoundError; malformed lines are skipped with a warning, as
    `softarm report` skips them.
    """
    return _read(path, "metrics", as_frame)


def read_reports(path, as_frame=None):
    """The evaluator's reports in a run's log, one row per evaluation.

    Columns: policy_version, baseline, time_ns, updates, env_steps, score,
    position_success_rate, steady_state_mean/p95/max_mm, tracking_mean/max_mm,
    mean_steps_to_reach, meets_paper_bars, is_best. DataFrame or dict as read_metrics.
    """
    return _read(path, "reports", as_frame)
