"""The isolator on the example frame, with and without the frame's in-plane
motion (README.md here).

    python run.py [--isolator path/to/isolator] [--out DIR] [--modes N]

builds the frame's files (frame.py) in DIR (default: target/examples/
frame-foundation under the repository), sweeps both descriptions with the
`isolator` command (default: target/release/isolator), writes their tables
(sweep-frame.csv, sweep-frame-z.csv), the command's T_P figures and
in-plane.svg (both T_P curves over each other), and prints what the
in-plane motion changes.
"""

from __future__ import annotations

import argparse
import csv
import math
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
import frame as fe  # noqa: E402


def sweep(cli: str, config: Path, out: Path) -> tuple[list[float], list[float]]:
    subprocess.run([cli, "sweep", "--config", str(config), "--from", "2", "--to", "400", "--points", "800", "--log",
                    "--csv", str(out), "--plot", str(out.with_suffix(".svg"))], check=True, capture_output=True)
    rows = list(csv.DictReader(line for line in out.read_text().splitlines() if not line.startswith("#")))
    return [float(r["frequency [Hz]"]) for r in rows], [float(r["T_P [dB]"]) for r in rows]


def overlay(path: Path, f: list[float], curves: dict[str, list[float]]) -> None:
    """Both T_P curves on one log-frequency axis, as a small SVG."""
    w, h, m = 720, 400, 50
    lo, hi = min(min(c) for c in curves.values()), max(max(c) for c in curves.values())
    x = lambda v: m + (math.log10(v) - math.log10(f[0])) / (math.log10(f[-1]) - math.log10(f[0])) * (w - 2 * m)
    y = lambda v: h - m - (v - lo) / (hi - lo) * (h - 2 * m)
    colours = ["#1f77b4", "#d62728"]
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
           f'<rect x="{m}" y="{m}" width="{w - 2 * m}" height="{h - 2 * m}" fill="none" stroke="#888"/>',
           f'<text x="{w / 2}" y="{h - 12}" text-anchor="middle">frequency [Hz], {f[0]:g}–{f[-1]:g}, log</text>',
           f'<text x="14" y="{h / 2}" transform="rotate(-90 14 {h / 2})" text-anchor="middle">'
           f'T_P [dB], {lo:.1f} to {hi:.1f}</text>']
    for k, (name, c) in enumerate(curves.items()):
        pts = " ".join(f"{x(a):.1f},{y(b):.1f}" for a, b in zip(f, c))
        out.append(f'<polyline points="{pts}" fill="none" stroke="{colours[k]}" stroke-width="1.5"/>')
        out.append(f'<text x="{m + 10}" y="{m + 18 + 16 * k}" fill="{colours[k]}">{name}</text>')
    out.append("</svg>")
    path.write_text("\n".join(out) + "\n")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--isolator", default=str(ROOT / "target" / "release" / "isolator"))
    ap.add_argument("--out", type=Path, default=ROOT / "target" / "examples" / "frame-foundation")
    ap.add_argument("--modes", type=int, default=40)
    a = ap.parse_args()
    frame = fe.write_all(a.out, a.modes)
    w, _ = frame.modes()
    f, full = sweep(a.isolator, a.out / "frame.toml", a.out / "sweep-frame.csv")
    _, flat = sweep(a.isolator, a.out / "frame-z.toml", a.out / "sweep-frame-z.csv")
    overlay(a.out / "in-plane.svg", f, {"the frame (x, y, z at the joints)": full,
                                        "the same frame, transverse only (z)": flat})
    diff = [p - q for p, q in zip(full, flat)]
    k = max(range(len(diff)), key=lambda i: abs(diff[i]))
    band = [d for d, x in zip(diff, f) if 20 <= x <= 200]
    print(f"frame: {len(frame.labels)} nodes, {frame.K.shape[0]} degrees of freedom, {a.modes} of its modes kept "
          f"(lowest {w[0] / (2 * math.pi):.1f} Hz), the static compliance for the rest")
    print(f"in-plane motion changes T_P by up to {diff[k]:+.2f} dB (at {f[k]:.1f} Hz); "
          f"over 20-200 Hz by {min(band):+.2f} to {max(band):+.2f} dB")
    print(f"wrote {a.out / 'in-plane.svg'}, sweep-frame(.csv, .svg), sweep-frame-z(.csv, .svg)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
