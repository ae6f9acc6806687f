#!/usr/bin/env python3
"""The demo's table: one row per pair and method, from each run's run.json and report.json.

    scripts/demo_table.py RUNS_DIR METHOD...

RUNS_DIR holds <pair>_<method>/ run folders and <pair>_<method>.exit files written by
scripts/demo.sh. A run that wrote no DSM shows dashes.
"""
import json
import pathlib
import sys

PAIRS = ("synchronic", "diachronic")


def figure(value, fmt="{:.2f}"):
    return "-" if value is None else fmt.format(value)


def row(runs, pair, method):
    name = f"{pair}_{method}"
    exit_file = runs / f"{name}.exit"
    code = exit_file.read_text().strip() if exit_file.exists() else "?"
    kept = mae = median = completeness = "-"
    run_log = runs / name / "run.json"
    if run_log.exists():
        units = json.loads(run_log.read_text())["units"]
        kept = f"{sum(u['status'] != 'failed' for u in units)}/{len(units)}"
    report = runs / name / "report.json"
    if report.exists():
        raw = json.loads(report.read_text())["variants"]["raw"]
        mae, median = figure(raw.get("mae")), figure(raw.get("median_abs"))
        completeness = figure(raw.get("completeness"), "{:.0%}")
    return (pair, method, code, kept, mae, median, completeness)


def main():
    runs, methods = pathlib.Path(sys.argv[1]), sys.argv[2:]
    header = ("pair", "method", "exit", "tiles kept", "MAE", "median |e|", "completeness")
    rows = [header] + [row(runs, p, m) for p in PAIRS for m in methods]
    widths = [max(len(r[i]) for r in rows) for i in range(len(header))]
    for r in rows:
        print("  ".join(c.ljust(w) if i < 2 else c.rjust(w) for i, (c, w) in
                        enumerate(zip(r, widths))))


if __name__ == "__main__":
    main()
