#!/usr/bin/env python3
"""Reads the BSAC paper's learning curves off its published figure, at given training episodes.

The paper gives its results as pictures only (the authors' repository, RickYang2016/Bayesian-Soft-
Actor-Critic, figures/hopper-v2.png and figures/walker2d-v2.png: seaborn line plots of the average
training-episode return against episodes, one line per algorithm). This finds the plot's white
grid lines, maps pixels to data through the tick values given, and at each episode takes the
median row of the pixels of each algorithm's line colour within +-2 columns. A line hidden under
one drawn later reads as '-'. One pixel is about 13 return units on Walker2d's figure and 9 on
Hopper's, and 7 episodes.

    /usr/bin/python3 experiments/paper_figure.py walker2d-v2.png --x-ticks 0 500 1000 1500 2000 2500 3000 \\
        --y-ticks 0 1000 2000 3000 4000 --episodes 500 800 1000 1500 2000 3000
"""
import argparse

import numpy as np
from PIL import Image

# seaborn's default palette, in the legend's order of the paper's figures.
LINES = {"BSAC": (76, 114, 176), "SAC": (221, 132, 82), "TD3": (85, 168, 104),
         "DDPG": (196, 78, 82), "PPO": (129, 114, 179)}


def grid_lines(white, axis, least):
    """Pixel positions of the white grid lines: single positions with more than `least` white
    pixels along `axis` (the white margins around the plot are blocks of many)."""
    counts = white.sum(axis=axis)
    hits = {i for i, c in enumerate(counts) if c > least}
    return sorted(i for i in hits if i - 1 not in hits and i + 1 not in hits)


def read(png, x_ticks, y_ticks, episodes):
    """{algorithm: [return at each episode, None where its line is hidden]}."""
    rgb = np.asarray(Image.open(png).convert("RGB")).astype(int)
    white = (rgb == 255).all(axis=2)
    xs = grid_lines(white, 0, white.shape[0] // 3)
    ys = grid_lines(white, 1, white.shape[1] // 3)[::-1]  # bottom first
    if len(xs) != len(x_ticks) or len(ys) != len(y_ticks):
        raise SystemExit(f"found {len(xs)} vertical and {len(ys)} horizontal grid lines "
                         f"({xs}, {ys}); give that many tick values")
    out = {}
    for name, colour in LINES.items():
        out[name] = []
        for e in episodes:
            col = int(round(np.interp(e, x_ticks, xs)))
            rows = np.nonzero((rgb[:, col - 2:col + 3] == colour).all(axis=2))[0]
            # Rows grow downwards: interpolate on -row, which grows with the return.
            out[name].append(float(np.interp(-np.median(rows), [-r for r in ys], y_ticks))
                             if rows.size else None)
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("png")
    p.add_argument("--x-ticks", type=float, nargs="+", required=True, help="the x tick values, left to right")
    p.add_argument("--y-ticks", type=float, nargs="+", required=True, help="the y tick values, bottom to top")
    p.add_argument("--episodes", type=float, nargs="+", required=True)
    args = p.parse_args()
    values = read(args.png, args.x_ticks, args.y_ticks, args.episodes)
    print("| episode | " + " | ".join(values) + " |")
    print("|---|" + "---|" * len(values))
    for i, e in enumerate(args.episodes):
        cells = ["-" if v[i] is None else f"{v[i]:.0f}" for v in values.values()]
        print(f"| {e:.0f} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
