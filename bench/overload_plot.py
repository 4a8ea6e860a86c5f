#!/usr/bin/env python3
"""Draws bench/overload.py's figures as an SVG: goodput as a fraction of the
heavy capacity, and the p99 latency of the successes over the unloaded
latency, against the offered load, one line per workload, with the targets
(80 % of capacity and 3x unloaded at 2x) marked. Standard library only.

    overload_plot.py FIGURES.json OUT.svg
"""

import json
import statistics
import sys

COLOURS = {"sweep": "#1f77b4", "simulation": "#d62728", "mix": "#2ca02c"}
W, H, PAD = 360, 260, 48


def panel(x0, title, ylabel, ymax, series, target):
    """One chart at horizontal offset x0: series is {name: [(x, y), ...]}."""
    xmax = max(x for points in series.values() for x, _ in points)
    sx = lambda x: x0 + PAD + x / xmax * (W - 1.5 * PAD)
    sy = lambda y: H - PAD + -min(y, ymax) / ymax * (H - 2 * PAD)
    out = [
        f'<text x="{x0 + W / 2}" y="20" text-anchor="middle" font-weight="bold">{title}</text>',
        f'<line x1="{sx(0)}" y1="{sy(0)}" x2="{sx(xmax)}" y2="{sy(0)}" stroke="black"/>',
        f'<line x1="{sx(0)}" y1="{sy(0)}" x2="{sx(0)}" y2="{sy(ymax)}" stroke="black"/>',
        f'<text x="{x0 + W / 2}" y="{H - 10}" text-anchor="middle">offered load (x heavy capacity)</text>',
        f'<text x="{x0 + 14}" y="{H / 2}" text-anchor="middle" '
        f'transform="rotate(-90 {x0 + 14} {H / 2})">{ylabel}</text>',
    ]
    for i in range(5):
        y = ymax * i / 4
        out.append(f'<text x="{sx(0) - 4}" y="{sy(y) + 4}" text-anchor="end">{y:g}</text>')
    for x in sorted({x for points in series.values() for x, _ in points}):
        out.append(f'<text x="{sx(x)}" y="{sy(0) + 16}" text-anchor="middle">{x:g}</text>')
    tx, ty = target
    out.append(f'<circle cx="{sx(tx)}" cy="{sy(ty)}" r="5" fill="none" stroke="grey" stroke-dasharray="2,2"/>')
    out.append(f'<text x="{sx(tx) + 8}" y="{sy(ty) - 6}" fill="grey">target</text>')
    for name, points in series.items():
        colour = COLOURS.get(name, "black")
        path = " ".join(f"{sx(x):.1f},{sy(y):.1f}" for x, y in points if y is not None)
        out.append(f'<polyline points="{path}" fill="none" stroke="{colour}" stroke-width="2"/>')
        for x, y in points:
            if y is not None:
                out.append(f'<circle cx="{sx(x):.1f}" cy="{sy(y):.1f}" r="3" fill="{colour}"/>')
    return out


def main():
    figures = json.load(open(sys.argv[1]))
    goodput, p99 = {}, {}
    for name, w in figures["workloads"].items():
        normal = statistics.mean(w["unloaded_s"].values())
        goodput[name] = [(r["level"], r["goodput_of_capacity"]) for r in w["levels"]]
        p99[name] = [
            (r["level"], None if r["p99_s"] is None else r["p99_s"] / normal) for r in w["levels"]
        ]
    body = panel(0, "Goodput", "successes / capacity", 1.25, goodput, (2, 0.8))
    body += panel(W, "Latency of successes", "p99 / unloaded", 4, p99, (2, 3))
    legend = []
    for i, name in enumerate(goodput):
        y = 40 + 16 * i
        legend.append(f'<rect x="{2 * W - 110}" y="{y - 9}" width="10" height="10" fill="{COLOURS.get(name, "black")}"/>')
        legend.append(f'<text x="{2 * W - 95}" y="{y}">{name}</text>')
    svg = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{2 * W}" height="{H}" '
        f'font-family="sans-serif" font-size="11">',
        f'<rect width="{2 * W}" height="{H}" fill="white"/>',
        *body,
        *legend,
        "</svg>",
    ]
    open(sys.argv[2], "w").write("\n".join(svg) + "\n")


if __name__ == "__main__":
    main()
