"""Convert Moses C. Nah's KUKA LBR iiwa 14 FRI logs (ModularRobotControl, MIT) to check CSVs.

The upstream logs are text written by the FRI client (``MyLBRClient.cpp``) once per controller
step, one line per step, e.g.::

    Time: 12.555000  q values: [-0.05600,  0.72323, ..., -0.00006]
    Time: 5.955000 Joint Angle [ 0.07152, ..., 0.24871]p0 Command[0.56434, 0.10551, 0.38457]

``Time`` [s] is the client's running sum of the FRI sample time (3 ms or 15 ms), printed with 6
decimals; the seven values are ``getMeasuredJointPosition()`` [rad] printed with 5 decimals.
Everything after the joint vector (the commanded end-effector position ``p0``) is dropped.

The output is the CSV ``limit-check check`` reads: a header ``t,iiwa_joint_1,...,iiwa_joint_7``
(the joint names of models/iiwa14) and the numbers' text copied unchanged (no unit conversion:
seconds and radians already; no re-rounding), optionally cut to ``--start`` <= t <= ``--stop``.

    python tests/data/recordings/convert.py UPSTREAM.txt OUT.csv [--start S] [--stop S]
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

JOINTS = [f"iiwa_joint_{i}" for i in range(1, 8)]
NUMBER = r"[-+]?\d+\.\d+"
LINE = re.compile(
    rf"Time:\s*(?P<t>{NUMBER})\s+(?:q values:|Joint Angle)\s*\[(?P<q>[^\]]*)\]"
)


def convert(source: Path, target: Path, start: float | None, stop: float | None) -> int:
    """Write the rows of ``source`` with ``start <= t <= stop`` to ``target``; return the count."""
    rows = []
    for number, line in enumerate(source.read_text().splitlines(), 1):
        match = LINE.match(line.strip())
        if match is None:
            raise ValueError(f"{source}:{number}: not an FRI log line: {line[:60]!r}")
        values = [v.strip() for v in match["q"].split(",")]
        if len(values) != len(JOINTS) or not all(re.fullmatch(NUMBER, v) for v in values):
            raise ValueError(f"{source}:{number}: expected 7 joint positions, got {values}")
        t = float(match["t"])
        if (start is None or t >= start) and (stop is None or t <= stop):
            rows.append(",".join([match["t"], *values]))
    target.write_text("t," + ",".join(JOINTS) + "\n" + "\n".join(rows) + "\n")
    return len(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path)
    parser.add_argument("target", type=Path)
    parser.add_argument("--start", type=float, help="first time stamp kept [s]")
    parser.add_argument("--stop", type=float, help="last time stamp kept [s]")
    args = parser.parse_args(argv)
    try:
        count = convert(args.source, args.target, args.start, args.stop)
    except (OSError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(f"{args.target}: {count} samples")
    return 0


if __name__ == "__main__":
    sys.exit(main())
