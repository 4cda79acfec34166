#!/usr/bin/python3
"""Renders a campaign report's index.html in headless Chromium and checks that the page and every image load and
are not blank (issue 22, item 4). Without DIR it first makes one: a 6-run campaign of the 20 s point-mass case
(configs/examples/point_mass_short.toml) and `breakup report` on it. Exit 0 pass, 1 fail, 77 skipped (no
chromium: scripts/install-deps installs the Debian package `chromium`).

    render_report.py --breakup PATH --source DIR [--report REPORT_DIR]
"""
import argparse
import html
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import numpy as np  # noqa: E402

SKIP = 77
CHECK_SCRIPT = """<script>
window.addEventListener('load', function () {
  var rows = Array.prototype.map.call(document.images, function (i) {
    return {src: i.getAttribute('src'), complete: i.complete, width: i.naturalWidth, height: i.naturalHeight};
  });
  var pre = document.createElement('pre');
  pre.id = 'render-result';
  pre.textContent = JSON.stringify({title: document.title, images: rows,
                                    text: document.body.innerText.length});
  document.body.appendChild(pre);
});
</script>
"""
CAMPAIGN = """case = "{case}"
runs = 6
seed = 20121003
design = "monte_carlo"

[[parameter]]
name = "entry_altitude"
target = "initial.altitude_km"
distribution = {{ normal = {{ mean = 129.0, sigma = 2.0 }} }}

[[parameter]]
name = "initial_attitude"
target = "initial.attitude.quaternion_wxyz"
distribution = "haar_quaternion"

[[parameter]]
name = "density_factor"
target = "environment.density_factor"
distribution = {{ uniform = {{ low = 0.8, high = 1.2 }} }}
"""


def blank(pixels):
    """True when an RGB(A) image is one colour, or nearly: under 0.5 % of its pixels differ from the most common."""
    rgb = pixels[..., :3].reshape(-1, 3)
    quantised = np.round(rgb * 255).astype(np.int64)
    keys = quantised[:, 0] * 65536 + quantised[:, 1] * 256 + quantised[:, 2]
    _, counts = np.unique(keys, return_counts=True)
    return 1.0 - counts.max() / keys.size < 0.005


def chromium_binary():
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


def make_report(breakup, source, work):
    campaign = os.path.join(work, "campaign.toml")
    with open(campaign, "w", encoding="utf-8") as handle:
        handle.write(CAMPAIGN.format(case=os.path.join(source, "configs/examples/point_mass_short.toml")))
    directory = os.path.join(work, "c")
    for command in ([breakup, "campaign", campaign, "-o", directory, "--workers", "2"],
                    [breakup, "report", directory, "--bootstrap", "100"]):
        result = subprocess.run(command, capture_output=True, text=True)
        if result.returncode != 0:
            sys.exit(f"FAIL: {' '.join(command)} exited {result.returncode}:\n{result.stdout}{result.stderr}")
    return os.path.join(directory, "report")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--breakup")
    parser.add_argument("--source")
    parser.add_argument("--report", help="an existing report folder (index.html, figures.txt)")
    args = parser.parse_args()
    chromium = chromium_binary()
    if chromium is None:
        print("SKIPPED: chromium is not installed (Debian package `chromium`; scripts/install-deps installs it), "
              "so the report is not rendered")
        return SKIP
    work = tempfile.mkdtemp(prefix="breakup_render_")
    report = args.report or make_report(args.breakup, args.source, work)
    with open(os.path.join(report, "figures.txt"), encoding="utf-8") as handle:
        figures = [line.strip() for line in handle if line.strip()]
    failures = []
    if not figures:
        failures.append("figures.txt lists no figure")
    # every PNG the report lists is a picture, not one colour
    shapes = {}
    for name in figures:
        try:
            pixels = mpimg.imread(os.path.join(report, name))
        except (OSError, ValueError, SyntaxError) as error:
            failures.append(f"{name}: not a readable PNG ({error})")
            continue
        shapes[name] = pixels.shape[:2]
        if blank(pixels):
            failures.append(f"{name}: blank (one colour)")
    # the page in Chromium: a copy of index.html beside it, with a script that reports every image on load
    with open(os.path.join(report, "index.html"), encoding="utf-8") as handle:
        page = handle.read()
    probe = os.path.join(report, "render_check.html")
    with open(probe, "w", encoding="utf-8") as handle:
        handle.write(page.replace("</body>", CHECK_SCRIPT + "</body>"))
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--allow-file-access-from-files",
             "--virtual-time-budget=30000", f"--user-data-dir={os.path.join(work, 'profile')}"]
    dom = subprocess.run([chromium, *flags, "--dump-dom", "file://" + os.path.abspath(probe)],
                         capture_output=True, text=True, timeout=300)
    os.remove(probe)
    found = re.search(r'<pre id="render-result">(.*?)</pre>', dom.stdout, re.S)
    if not found:
        failures.append(f"chromium gave no render result (exit {dom.returncode}): {dom.stderr[-2000:]}")
    else:
        result = json.loads(html.unescape(found.group(1)))
        images = result["images"]
        sources = [i["src"] for i in images]
        for name in figures:
            if name not in sources:
                failures.append(f"{name}: listed in figures.txt but not on the page")
        for image in images:
            if not image["complete"] or image["width"] == 0 or image["height"] == 0:
                failures.append(f"{image['src']}: did not load in chromium ({image['width']} x {image['height']})")
            elif image["src"] in shapes and (image["height"], image["width"]) != shapes[image["src"]]:
                height, width = shapes[image["src"]]
                failures.append(f"{image['src']}: chromium decoded {image['width']} x {image['height']}, "
                                f"the file is {width} x {height}")
        if result["text"] < 200:
            failures.append(f"the page shows only {result['text']} characters of text")
        print(f"chromium: '{result['title']}', {len(images)} images loaded and decoded, {result['text']} characters")
    # the page as a screenshot: not blank
    shot = os.path.join(work, "page.png")
    subprocess.run([chromium, *flags, "--window-size=1200,2400", f"--screenshot={shot}",
                    "file://" + os.path.abspath(os.path.join(report, "index.html"))],
                   capture_output=True, text=True, timeout=300)
    if not os.path.exists(shot):
        failures.append("chromium wrote no screenshot")
    elif blank(mpimg.imread(shot)):
        failures.append("the page's screenshot is blank")
    for failure in failures:
        print("FAIL:", failure)
    if not failures:
        print(f"PASS: {report}/index.html renders; {len(figures)} figures not blank")
        shutil.rmtree(work, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
