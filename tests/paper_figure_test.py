#!/usr/bin/env python3
"""experiments/paper_figure.py against a figure drawn with known curves.

Draws a seaborn-like plot (grey background, white grid lines at ticks 0..3000 and 0..4000, the
palette's line colours) with BSAC rising linearly from 0 to 3900 and SAC flat at 1800, TD3 drawn
over SAC from episode 1500 on, then reads it back: within two pixels of the drawn values, and
hidden where a later line covers it. Skipped without python3-pil.
Usage: paper_figure_test.py SOURCE_DIR
"""
import importlib.util
import sys
import tempfile
from pathlib import Path

try:
    from PIL import Image, ImageDraw
except ImportError:
    print("skipped: needs python3-pil")
    sys.exit(0)


def main() -> int:
    spec = importlib.util.spec_from_file_location(
        "paper_figure", Path(sys.argv[1]) / "experiments" / "paper_figure.py")
    fig = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fig)
    xs, ys = [103 + 75 * k for k in range(7)], [409, 330, 250, 171, 91]  # as the paper's figure
    x_ticks, y_ticks = [500.0 * k for k in range(7)], [1000.0 * k for k in range(5)]
    px = lambda e: 103 + 75 * e / 500
    py = lambda r: 409 - (409 - 91) * r / 4000
    image = Image.new("RGB", (640, 480), (255, 255, 255))  # white margins, as seaborn's
    draw = ImageDraw.Draw(image)
    draw.rectangle([80, 58, 575, 426], fill=(234, 234, 242))
    for x in xs:
        draw.line([(x, 58), (x, 426)], fill=(255, 255, 255))
    for y in ys:
        draw.line([(80, y), (575, y)], fill=(255, 255, 255))
    draw.line([(px(0), py(0)), (px(3000), py(3900))], fill=fig.LINES["BSAC"], width=2)
    draw.line([(px(0), py(1800)), (px(3000), py(1800))], fill=fig.LINES["SAC"], width=2)
    draw.line([(px(1500), py(1800)), (px(3000), py(1800))], fill=fig.LINES["TD3"], width=3)
    with tempfile.TemporaryDirectory() as tmp:
        png = Path(tmp) / "figure.png"
        image.save(png)
        episodes = [500, 1000, 2000, 2500]
        got = fig.read(str(png), x_ticks, y_ticks, episodes)
        failures = []
        try:
            fig.read(str(png), x_ticks[:-1], y_ticks, episodes)
            failures.append("a figure with more grid lines than ticks was read")
        except SystemExit as e:
            if "give that many tick values" not in str(e):
                failures.append(f"wrong message for too few ticks: {e}")
    want = {"BSAC": [3900 * e / 3000 for e in episodes], "SAC": [1800, 1800, None, None],
            "TD3": [None, None, 1800, 1800], "DDPG": [None] * 4}
    pixel = 4000 / (409 - 91)  # return units per pixel
    for name, values in want.items():
        for e, w, g in zip(episodes, values, got[name]):
            if (w is None) != (g is None) or (w is not None and abs(g - w) > 2 * pixel):
                failures.append(f"{name} at episode {e}: read {g}, drawn {w}")
    for f in failures:
        print("FAIL:", f)
    print("paper_figure: %d checks failed" % len(failures) if failures else "paper_figure: ok")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
