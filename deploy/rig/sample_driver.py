#!/usr/bin/env python3
"""A sample softarm-rig driver: a separate program that speaks the driver protocol on
standard input and output, as a lab's driver for a real arm would (docs/operations.md,
"Running on a real arm").

softarm-rig starts it (`softarm-rig --rig.driver "python3 deploy/rig/sample_driver.py
--arm hidden.conf"`) and writes one line per control step:

    cmd,SEQ,c1,c2,c3,c4,c5,c6        chamber commands in mm (SEQ counts from 0)

and the driver answers each with one line:

    meas,SEQ,x,y,z[,l1,...,l6]       the tip in the tracker frame (mm), and optionally
                                     the measured chamber lengths
    fault,SEQ,TEXT                   the driver cannot carry the command out

Here the "arm" is simulated: the geometry and actuation (arm.* and actuation.* keys) of a
config file the rest of softarm is not told about (--arm), through the `softarm` Python
package (docs/python.md: Arm, Actuator), plus Gaussian tracker noise. A real driver
replaces `Plant` with its serial port, DAQ or vendor SDK and keeps the loop as it is.
Flush after every answer: the rig waits for it.
"""
import argparse
import math
import random
import sys


class Plant:
    """The hidden arm: commands -> actuation -> chamber lengths -> tip."""

    def __init__(self, arm_file, noise_mm, seed):
        import softarm  # the package of libs/python (PYTHONPATH=build/python)

        self.arm = softarm.Arm.from_config(arm_file) if arm_file else softarm.Arm()
        self.actuator = softarm.Actuator(arm_file) if arm_file else softarm.Actuator()
        self.actuator.rest(self.arm.initial_lengths)
        # 3-D RMS noise: per coordinate noise / sqrt(3).
        self.sigma = noise_mm / math.sqrt(3.0)
        self.rng = random.Random(seed)

    def step(self, commands):
        lengths = self.arm.clamp(self.actuator.step(commands))
        tip = self.arm.fk(lengths)
        tip = [float(v) + self.rng.gauss(0.0, self.sigma) for v in tip]
        return tip, [float(v) for v in lengths]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--arm", default="", help="config file of the hidden arm (arm.*, actuation.*)")
    p.add_argument("--noise-mm", type=float, default=0.2, help="tracker noise, 3-D RMS, mm")
    p.add_argument("--seed", type=int, default=1, help="noise seed")
    p.add_argument("--lengths", action="store_true", help="also report l1..l6")
    p.add_argument("--fault-after", type=int, default=-1,
                   help="answer `fault` from this SEQ on (tests the rig's fault path)")
    args = p.parse_args()
    try:
        plant = Plant(args.arm, args.noise_mm, args.seed)
    except Exception as e:  # an unusable config or no softarm package: say why, exit
        print(f"sample_driver: {e}", file=sys.stderr)
        return 2
    out = sys.stdout
    while True:
        line = sys.stdin.readline()
        if not line:
            return 0  # the rig closed our input: it is done with us
        fields = line.strip().split(",")
        seq = fields[1] if len(fields) > 1 else "0"
        try:
            if fields[0] != "cmd" or len(fields) != 8:
                raise ValueError(f"not a cmd line: {line.strip()[:80]!r}")
            int(seq)
            commands = [float(f) for f in fields[2:]]
            if not all(math.isfinite(c) for c in commands):
                raise ValueError("non-finite command")
        except ValueError as e:
            out.write(f"fault,{seq},{e}\n")
            out.flush()
            continue
        if 0 <= args.fault_after <= int(seq):
            out.write(f"fault,{seq},sample driver: injected fault\n")
            out.flush()
            continue
        tip, lengths = plant.step(commands)
        answer = "meas,%s,%.4f,%.4f,%.4f" % (seq, *tip)
        if args.lengths:
            answer += "".join(",%.4f" % v for v in lengths)
        out.write(answer + "\n")
        out.flush()


if __name__ == "__main__":
    sys.exit(main())
