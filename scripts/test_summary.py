#!/usr/bin/env python3
"""Summarise catkin's JUnit XML results: one line per suite, then 'N passed, N failed'."""
import argparse
import os
import sys
import xml.etree.ElementTree as ET


def main(root):
    passed = failed = skipped = 0
    failures = []
    files = []
    for d, _, names in os.walk(root):
        files += [os.path.join(d, n) for n in names if n.endswith(".xml")]
    for path in sorted(files):
        try:
            tree = ET.parse(path)
        except ET.ParseError as e:
            failures.append(f"{path}: unreadable result file ({e})")
            failed += 1
            continue
        suites = [tree.getroot()] if tree.getroot().tag == "testsuite" else tree.getroot().iter("testsuite")
        for suite in suites:
            s_pass = s_fail = s_skip = 0
            for case in suite.iter("testcase"):
                name = f"{case.get('classname', '')}.{case.get('name', '')}"
                if case.find("failure") is not None or case.find("error") is not None:
                    s_fail += 1
                    failures.append(f"{os.path.basename(path)}: {name}")
                elif case.find("skipped") is not None or case.get("status") == "notrun":
                    s_skip += 1
                else:
                    s_pass += 1
            print(f"  {os.path.basename(path):60s} {s_pass:4d} passed {s_fail:3d} failed {s_skip:3d} skipped")
            passed += s_pass
            failed += s_fail
            skipped += s_skip
    if not files:
        print("no test results found in", root)
        failed += 1
    for f in failures:
        print("  FAILED:", f)
    print(f"{passed} passed, {failed} failed, {skipped} skipped")
    return 1 if failed else 0


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("results", nargs="?", default="build/test_results",
                    help="directory of the JUnit XML files (default build/test_results)")
    a = ap.parse_args()
    if not os.path.isdir(a.results):
        ap.error("no such directory: '%s'" % a.results)
    sys.exit(main(a.results))
