"""Look at the HTML report's MathML in a real browser: write the report of a spec and screenshot
``index.html`` with headless Chromium at 1280 and 800 px wide. Not part of the test suite (which
checks the HTML structurally and must not need a browser).

    python bench/html_math_chromium.py [SPEC ...] [--out DIR]

Needs ``chromium`` on PATH (Debian: ``apt-get install chromium``). Prints the PNG paths and, for
each, whether the page holds a ``<math>`` element; look at the PNGs.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WIDTHS = (1280, 800)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("specs", nargs="*", default=[str(ROOT / "specs" / "flywheel_cart.yaml"),
                                                      str(ROOT / "specs" / "slip.yaml")])
    parser.add_argument("--out", default=None, help="folder for the report and the screenshots")
    args = parser.parse_args()
    browser = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    if browser is None:
        print("chromium not found on PATH (Debian: apt-get install chromium)", file=sys.stderr)
        return 2
    out = Path(args.out or tempfile.mkdtemp(prefix="hybridroute-html-"))
    report = out / "report"
    subprocess.run([sys.executable, "-m", "hybridroute", "report", *args.specs, "--out", str(report), "--no-plots"],
                   check=False)
    page = report / "index.html"
    text = page.read_text(encoding="utf-8")
    print(f"{page}: {text.count('<math ')} <math> element(s)")
    for width in WIDTHS:
        png = out / f"report-{width}.png"
        subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                        f"--screenshot={png}", f"--window-size={width},2000", page.as_uri()],
                       check=True, capture_output=True, timeout=120)
        print(png)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
