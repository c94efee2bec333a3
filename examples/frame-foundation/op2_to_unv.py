"""A Nastran normal-modes result (SOL 103) as the universal file that
`[foundation] kind = "modal"` reads (docs/foundations.md).

    python op2_to_unv.py model.op2 --bdf model.bdf -o model.unv --damping-ratio 0.02
        [--nodes 101,102,...] [--length-factor 1000 --force-factor 1]
        [--min-frequency 0.1]

reads the eigenvectors of the OP2 file (PARAM,POST,-1; the DISP of the grids
you need, at least the joints) and the grid points of the bulk data file,
and writes datasets 164 (units), 2411 (the grids, global coordinates) and
55 (each mode: frequency, modal mass, damping ratio, the six values per
grid). Nastran's default normalisation (EIGRL/EIGR NORM=MASS) gives modal
masses of 1; with another normalisation the LAMA table's generalised masses
are used when the OP2 has them. Nastran is unitless: give the factors that
turn the model's units into SI as a universal file does (an SI value is the
model's divided by the factor: mm-N-t-s is --length-factor 1000
--force-factor 1). Real modes carry no damping: --damping-ratio (required)
writes one for every mode (the isolator's damping_ratio can override it).
Modes below --min-frequency (default 0.1 Hz) are the rigid-body modes of a
free structure and are left out. The grids must give their displacements
in the global frame (CD = 0 on the GRID cards): the universal file's shapes
are global.

Needs pyNastran (`pip install pyNastran`), which the project itself does
not depend on.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np


def fortran(x: float, digits: int = 16, width: int = 25) -> str:
    mant, exp = f"{x:.{digits}E}".split("E")
    return f"{mant}E{int(exp):+03d}".rjust(width)


def modes_of(op2):
    """(mode numbers, ω² values, node ids, data (modes, nodes, 6)) of the
    OP2's first normal-modes result: an eigenvector table, or a
    displacement table of modes (what some writers produce)."""
    candidates = list(op2.eigenvectors.values())
    candidates += [d for d in op2.displacements.values() if getattr(d, "analysis_code", None) == 2]
    if not candidates:
        raise SystemExit("op2_to_unv: no normal modes in the OP2 file (SOL 103 with DISP output and PARAM,POST,-1)")
    v = candidates[0]
    grids = v.node_gridtype[:, 1] == 1  # grid points, not scalar or extra points
    return np.asarray(v.modes), np.asarray(v.eigns, float), v.node_gridtype[grids, 0], np.asarray(v.data, float)[:, grids, :]


def generalised_masses(op2, count: int) -> np.ndarray:
    for lama in getattr(op2, "eigenvalues", {}).values():
        m = np.asarray(getattr(lama, "generalized_mass", []), float)
        if m.size >= count and np.all(m[:count] > 0):
            return m[:count]
    return np.ones(count)


def convert(op2_path: Path, bdf_path: Path, out: Path, nodes: list[int] | None, length: float, force: float,
            zeta: float, min_frequency: float = 0.1) -> int:
    """Writes the universal file; returns the number of modes written."""
    from pyNastran.bdf.bdf import BDF
    from pyNastran.op2.op2 import OP2

    op2 = OP2(debug=None)
    op2.read_op2(str(op2_path))
    bdf = BDF(debug=None)
    bdf.read_bdf(str(bdf_path), xref=True, punch=bdf_path.suffix.lower() == ".pch")
    numbers, eigns, ids, data = modes_of(op2)
    local = sorted(int(n) for n in ids if int(n) in bdf.nodes and (bdf.nodes[int(n)].cd or 0) != 0
                   and (nodes is None or int(n) in set(nodes)))
    if local:
        raise SystemExit(f"op2_to_unv: grids {local[:10]} give their displacements in a local frame (CD != 0); "
                         "rerun Nastran with CD = 0 at these grids, or rotate the shapes into the global frame")
    keep = [k for k, n in enumerate(ids) if nodes is None or int(n) in set(nodes)]
    if nodes is not None:
        missing = sorted(set(nodes) - {int(ids[k]) for k in keep})
        if missing:
            raise SystemExit(f"op2_to_unv: the OP2's modes give no values at grids {missing}")
    mass = generalised_masses(op2, len(numbers))
    lines = ["    -1", "   164", f"{1 if (length, force) == (1.0, 1.0) else 0:>10}{'SI' if (length, force) == (1.0, 1.0) else 'model':<20}{2:>10}",
             fortran(length) + fortran(force) + fortran(1.0), fortran(273.15), "    -1", "    -1", "  2411"]
    for k in keep:
        n = int(ids[k])
        if n not in bdf.nodes:
            raise SystemExit(f"op2_to_unv: grid {n} is not in {bdf_path}")
        xyz = bdf.nodes[n].get_position()  # global coordinates
        lines += [f"{n:>10}{1:>10}{1:>10}{11:>10}", "".join(fortran(float(x)) for x in xyz)]
    lines.append("    -1")
    written = 0
    for r, (number, eig) in enumerate(zip(numbers, eigns)):
        freq = math.sqrt(max(eig, 0.0)) / (2 * math.pi)
        if freq < min_frequency:
            print(f"op2_to_unv: mode {number} ({freq:.3g} Hz, below --min-frequency {min_frequency:g} Hz) is a "
                  "rigid-body mode: left out", file=sys.stderr)
            continue
        written += 1
        lines += ["    -1", "    55", f"Nastran mode {number}", str(op2_path.name), "NONE", "NONE", "NONE",
                  "".join(f"{v:>10}" for v in (1, 2, 3, 8, 2, 6)),
                  "".join(f"{v:>10}" for v in (2, 4, 1, int(number))),
                  fortran(freq) + fortran(float(mass[r])) + fortran(zeta) + fortran(0.0)]
        for k in keep:
            lines += [f"{int(ids[k]):>10}", "".join(fortran(float(x)) for x in data[r, k])]
        lines.append("    -1")
    out.write_text("\n".join(lines) + "\n")
    return written


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("op2", type=Path)
    ap.add_argument("--bdf", type=Path, required=True, help="the bulk data (or punch) file with the GRID cards")
    ap.add_argument("-o", "--out", type=Path, required=True)
    ap.add_argument("--nodes", help="comma-separated grid ids to keep (default: every grid of the eigenvectors)")
    ap.add_argument("--length-factor", type=float, default=1.0)
    ap.add_argument("--force-factor", type=float, default=1.0)
    ap.add_argument("--damping-ratio", type=float, required=True,
                    help="the viscous damping ratio of every mode (Nastran's real modes have none)")
    ap.add_argument("--min-frequency", type=float, default=0.1, help="modes below it (Hz) are left out as rigid-body modes")
    a = ap.parse_args()
    nodes = None if a.nodes is None else [int(x) for x in a.nodes.split(",")]
    n = convert(a.op2, a.bdf, a.out, nodes, a.length_factor, a.force_factor, a.damping_ratio, a.min_frequency)
    print(f"wrote {n} modes to {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
