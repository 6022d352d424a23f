"""Write tests/durations.json from a pytest JUnit XML report of the whole suite.

    pytest tests -n 2 --dist worksteal --junitxml=run.xml -o junit_duration_report=total
    python tools/test_durations.py run.xml --wall-s 375 --quiet-wall-s 375

Each test's seconds (setup, call and teardown) are scaled by ``--quiet-wall-s /
--wall-s``, so a report taken on a loaded machine gives the seconds of a quiet one; only
tests of at least ``--min-s`` quiet seconds are kept. tests/conftest.py reads the file to
hand the long tests out first and to mark the long ones ``heavy`` (left out of
``make test-fast``).
"""

from __future__ import annotations

import argparse
import json
import xml.etree.ElementTree as ET
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "tests" / "durations.json"


def node_id(case: ET.Element) -> str:
    """``folder/test_file.py::test_name[params]`` of a JUnit test case."""
    *parts, module = case.get("classname", "").split(".")
    path = "/".join([*parts[1:], module]) + ".py"  # the first part is "tests"
    return f"{path}::{case.get('name')}"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("report", type=Path, help="JUnit XML of the whole suite")
    p.add_argument("--wall-s", type=float, required=True, help="the report's wall seconds")
    p.add_argument("--quiet-wall-s", type=float, required=True, help="the same on a quiet machine")
    p.add_argument("--min-s", type=float, default=0.5, help="keep tests of this many seconds")
    args = p.parse_args(argv)
    scale = args.quiet_wall_s / args.wall_s
    seconds = {
        node_id(case): round(float(case.get("time", 0.0)) * scale, 1)
        for case in ET.parse(args.report).getroot().iter("testcase")
    }
    kept = dict(sorted((k, v) for k, v in seconds.items() if v >= args.min_s))
    OUT.write_text(json.dumps(kept, indent=0, ensure_ascii=False) + "\n")
    print(f"{len(kept)} of {len(seconds)} tests, {sum(kept.values()):.0f} s, into {OUT}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
