#!/usr/bin/env python3
"""Report cost at campaign scale on real run files (issue 6 §6: 1,000 ATV-3 runs under 30 s).

Flying 1,000 ATV-3 runs takes about half a day on 2 cores, so this assembles an N-run campaign from the
completed run files of an existing (small) campaign: `breakup plan` draws the N runs' inputs, and run k is
a copy of completed run k mod M with its run_id attribute rewritten. The tracks, bodies, events and sizes
are those of real runs, so merge and report do the work they would do on N real runs; the statistics
themselves mean nothing (the outputs repeat and do not match the inputs). Not part of the test run.

usage: tests/benchmarks/report_scale.py SOURCE_CAMPAIGN_DIR [--runs N] [--work DIR] [--breakup BIN]
prints the wall time and peak resident memory of `breakup merge` and `breakup report`.
"""
import argparse
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import time

import h5py

ROOT = pathlib.Path(__file__).resolve().parents[2]


def timed(command):
    """Wall time [s] and peak resident memory [MiB] of `command` (its largest process, report.py included)."""
    start = time.perf_counter()
    child = subprocess.Popen(command, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(child.pid, 0)
    wall_s = time.perf_counter() - start
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode != 0:
        sys.exit(f"{' '.join(command)}: exit {child.returncode}")
    return wall_s, usage.ru_maxrss / 1024.0  # ru_maxrss in KiB on Linux


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=pathlib.Path, help="campaign directory with completed run files")
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--work", type=pathlib.Path, help="where to build the campaign (default: a temp dir)")
    parser.add_argument("--breakup", type=pathlib.Path, default=ROOT / "build/release/campaign/breakup")
    args = parser.parse_args()

    completed = []
    for path in sorted((args.source / "runs").glob("run_*.h5")):
        with h5py.File(path, "r") as run:
            if run.attrs["status"] in (b"completed", "completed"):
                completed.append(path)
    if not completed:
        sys.exit(f"{args.source / 'runs'}: no completed run files")

    work = args.work or pathlib.Path(tempfile.mkdtemp(prefix="breakup_report_scale_"))
    work.mkdir(parents=True, exist_ok=True)
    campaign_dir = work / "campaign"
    if campaign_dir.exists():
        shutil.rmtree(campaign_dir)
    # The source campaign's own file, with N runs and its case path made absolute.
    text = (args.source / "campaign.toml").read_text()
    plan = (args.source / "plan.toml").read_text()
    case_file = re.search(r"^case_file = '(.*)'$", plan, re.M).group(1)
    text = re.sub(r"^runs = \d+$", f"runs = {args.runs}", text, flags=re.M)
    text = re.sub(r'^case = ".*"$', f'case = "{case_file}"', text, flags=re.M)
    campaign_file = work / "campaign.toml"
    campaign_file.write_text(text)
    subprocess.run([str(args.breakup), "plan", str(campaign_file), "-o", str(campaign_dir)], check=True,
                   stdout=subprocess.DEVNULL)
    for k in range(args.runs):
        target = campaign_dir / "runs" / f"run_{k:06d}.h5"
        shutil.copyfile(completed[k % len(completed)], target)
        with h5py.File(target, "r+") as run:
            run.attrs.modify("run_id", k)

    merge_s, merge_rss = timed([str(args.breakup), "merge", str(campaign_dir)])
    report_s, report_rss = timed([str(args.breakup), "report", str(campaign_dir)])
    size_mb = (campaign_dir / "campaign.h5").stat().st_size / 1e6
    print(f"{args.runs} runs from {len(completed)} completed run files of {args.source}")
    print(f"merge   {merge_s:7.2f} s wall, peak RSS {merge_rss:6.0f} MiB, campaign.h5 {size_mb:.0f} MB")
    print(f"report  {report_s:7.2f} s wall, peak RSS {report_rss:6.0f} MiB")
    print(f"work    {work}")


if __name__ == "__main__":
    main()
