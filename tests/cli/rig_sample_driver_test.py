"""deploy/rig/sample_driver.py speaks the rig's driver protocol (docs/operations.md,
"Running on a real arm"): one answer per command with its SEQ, the hidden arm's tip (not
the nominal arm's), `fault` lines for what it cannot do, exit 0 when its input closes.

Run by ctest (tests/cli/CMakeLists.txt) with PYTHONPATH=<build>/python; skipped without
the softarm package.
"""

import os
import subprocess
import sys

import pytest

softarm = pytest.importorskip("softarm")

SOURCE = os.path.join(os.path.dirname(__file__), "..", "..")
DRIVER = os.path.join(SOURCE, "deploy", "rig", "sample_driver.py")
HIDDEN = os.path.join(SOURCE, "deploy", "rig", "hidden_arm.conf")


def talk(lines, *args):
    p = subprocess.run([sys.executable, DRIVER, *args], input="".join(l + "\n" for l in lines),
                       capture_output=True, text=True, timeout=60)
    return p.returncode, p.stdout.splitlines(), p.stderr


def test_answers_every_command_with_its_seq_and_the_hidden_arms_tip():
    cmd = ",".join(["160"] * 6)
    code, out, err = talk([f"cmd,{s},{cmd}" for s in range(3)], "--arm", HIDDEN,
                          "--noise-mm", "0")
    assert code == 0, err
    assert len(out) == 3
    hidden = softarm.Arm.from_config(HIDDEN).fk([160] * 6)
    nominal = softarm.fk([160] * 6)
    for s, line in enumerate(out):
        f = line.split(",")
        assert f[0] == "meas" and f[1] == str(s) and len(f) == 5, line
        tip = [float(v) for v in f[2:]]
        assert max(abs(a - b) for a, b in zip(tip, hidden)) < 1e-3
        assert max(abs(a - b) for a, b in zip(tip, nominal)) > 1.0


def test_lengths_noise_and_faults():
    cmd = ",".join(["165"] * 6)
    code, out, err = talk([f"cmd,0,{cmd}", "hello", f"cmd,1,{cmd}", f"cmd,2,160,160,nan,1,1,1",
                           f"cmd,3,{cmd}"], "--arm", HIDDEN, "--lengths", "--fault-after", "3")
    assert code == 0, err
    assert len(out) == 5
    assert out[0].startswith("meas,0,") and len(out[0].split(",")) == 11
    assert out[1].startswith("fault,0,not a cmd line")
    assert out[2].startswith("meas,1,")
    assert out[3].startswith("fault,2,non-finite")
    assert out[4] == "fault,3,sample driver: injected fault"


def test_an_unusable_arm_file_exits_nonzero_saying_why():
    code, out, err = talk([], "--arm", "/nonexistent/arm.conf")
    assert code == 2
    assert "sample_driver:" in err
