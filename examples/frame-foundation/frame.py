"""A small steel frame as the isolator's foundation, built with its own
beam elements: the finite-element model an engineer would have of a
machine's base frame, written as the universal file `kind = "modal"` reads.

The frame lies in the plane z = 0 of the isolator's frame (z down): a ring
of square hollow steel tubes through the paper preset's six bottom joints
A1…A6, and four spokes from A2, A4, A5, A6 to corner posts clamped at
(±0.6, ±0.6) m. Each beam is two 3-D Euler–Bernoulli elements (axial,
torsion, bending about both axes, consistent mass). The frame bends in its
own plane as readily as out of it, which the plate of the paper cannot.

    python frame.py OUT_DIR [--modes N]

writes OUT_DIR/frame.unv (datasets 164, 2411 and 55: the lowest N modes,
all if N is not given, six values per node, every digit), the same modes
without their in-plane parts as frame-z.unv, the static compliance at the
joints as static.csv (18 x 18, m/N, x, y, z of A1, then A2, ...) and an
isolator description for each (frame.toml, frame-z.toml).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

# the paper preset's bottom joints A1..A6 (m)
JOINTS = np.array([
    [-0.039384, 0.216446, 0.0], [-0.137395, 0.171821, 0.0], [0.080104, -0.204898, 0.0],
    [0.137395, 0.171821, 0.0], [0.167756, -0.14233, 0.0], [-0.080104, -0.204898, 0.0],
])
CORNERS = np.array([[0.6, 0.6, 0.0], [-0.6, 0.6, 0.0], [-0.6, -0.6, 0.0], [0.6, -0.6, 0.0]])
# the ring in angular order, and the spokes (joint index, corner index)
RING = [5, 2, 4, 3, 0, 1]
SPOKES = [(3, 0), (1, 1), (5, 2), (4, 3)]
# steel, square hollow section 20 x 20 x 1.5 mm
E, G, RHO = 2.1e11, 8.1e10, 7850.0
A = 0.020**2 - 0.017**2
I = (0.020**4 - 0.017**4) / 12.0
JT = 4.0 * 0.0185**4 * 0.0015 / (4 * 0.0185)  # Bredt: 4 A_m^2 t / perimeter
DAMPING_RATIO = 0.02
ELEMENTS_PER_BEAM = 2


class Frame:
    """Nodes (labels 1..6 are the joints A1..A6, 11..14 the clamped
    corners, 101.. the beams' inner nodes), the stiffness K and mass M over
    the free degrees of freedom (x, y, z, rx, ry, rz of each node)."""

    def __init__(self) -> None:
        coords = {i + 1: JOINTS[i] for i in range(6)}
        coords.update({11 + c: CORNERS[c] for c in range(4)})
        beams = [(RING[k] + 1, RING[(k + 1) % 6] + 1) for k in range(6)]
        beams += [(j + 1, 11 + c) for j, c in SPOKES]
        elements = []
        label = 101
        for a, b in beams:
            chain = [a]
            for s in range(1, ELEMENTS_PER_BEAM):
                coords[label] = coords[a] + (coords[b] - coords[a]) * s / ELEMENTS_PER_BEAM
                chain.append(label)
                label += 1
            chain.append(b)
            elements += list(zip(chain[:-1], chain[1:]))
        self.coords = coords
        self.labels = sorted(coords)
        index = {n: k for k, n in enumerate(self.labels)}
        ndof = 6 * len(self.labels)
        K = np.zeros((ndof, ndof))
        M = np.zeros((ndof, ndof))
        for a, b in elements:
            ke, me = beam(coords[a], coords[b])
            dofs = np.r_[6 * index[a]:6 * index[a] + 6, 6 * index[b]:6 * index[b] + 6]
            K[np.ix_(dofs, dofs)] += ke
            M[np.ix_(dofs, dofs)] += me
        fixed = [6 * index[11 + c] + k for c in range(4) for k in range(6)]
        self.free = np.array([d for d in range(ndof) if d not in set(fixed)])
        self.K = K[np.ix_(self.free, self.free)]
        self.M = M[np.ix_(self.free, self.free)]
        self.index = index

    def dof(self, label: int, k: int) -> int:
        """The free-DOF index of direction k (0..5) of node `label`."""
        return int(np.searchsorted(self.free, 6 * self.index[label] + k))

    def joint_dofs(self) -> list[int]:
        """The 18 translations of A1..A6, x, y, z of each."""
        return [self.dof(i + 1, k) for i in range(6) for k in range(3)]

    def modes(self):
        """Natural frequencies (rad/s) and mass-normalised shapes (columns)."""
        L = np.linalg.cholesky(self.M)
        Li = np.linalg.inv(L)
        w2, y = np.linalg.eigh(Li @ self.K @ Li.T)
        phi = Li.T @ y
        return np.sqrt(w2), phi

    def static_compliance(self) -> np.ndarray:
        """K⁻¹ at the joints' 18 translations, m/N."""
        j = self.joint_dofs()
        return np.linalg.inv(self.K)[np.ix_(j, j)]


def beam(p: np.ndarray, q: np.ndarray):
    """Stiffness and consistent mass (12 x 12, global axes) of a 3-D
    Euler-Bernoulli beam from p to q in the plane z = 0."""
    d = q - p
    L = float(np.linalg.norm(d))
    ex = d / L
    ez = np.array([0.0, 0.0, 1.0])
    ey = np.cross(ez, ex)
    lam = np.vstack([ex, ey, ez])
    k = np.zeros((12, 12))
    m = np.zeros((12, 12))
    # axial and torsion
    for (i, j), s in (((0, 6), E * A / L), ((3, 9), G * JT / L)):
        k[np.ix_([i, j], [i, j])] += s * np.array([[1, -1], [-1, 1]])
    for (i, j), s in (((0, 6), RHO * A * L / 6), ((3, 9), RHO * 2 * I * L / 6)):
        m[np.ix_([i, j], [i, j])] += s * np.array([[2, 1], [1, 2]])
    # bending: v with rz (about local z), w with ry (about local y)
    kb = E * I / L**3 * np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L * L, -6 * L, 2 * L * L],
                                  [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L * L, -6 * L, 4 * L * L]])
    mb = RHO * A * L / 420 * np.array([[156, 22 * L, 54, -13 * L], [22 * L, 4 * L * L, 13 * L, -3 * L * L],
                                       [54, 13 * L, 156, -22 * L], [-13 * L, -3 * L * L, -22 * L, 4 * L * L]])
    flip = np.diag([1, -1, 1, -1])  # w, ry: the rotation's sign turns
    for dofs, f in (([1, 5, 7, 11], np.eye(4)), ([2, 4, 8, 10], flip)):
        k[np.ix_(dofs, dofs)] += f @ kb @ f
        m[np.ix_(dofs, dofs)] += f @ mb @ f
    T = np.kron(np.eye(4), lam)
    return T.T @ k @ T, T.T @ m @ T


def fortran(x: float, digits: int = 16, width: int = 25) -> str:
    """x as 1PE25.16 writes it."""
    mant, exp = f"{x:.{digits}E}".split("E")
    return f"{mant}E{int(exp):+03d}".rjust(width)


def write_unv(path: Path, frame: Frame, omega: np.ndarray, phi: np.ndarray, in_plane: bool = True) -> None:
    """Datasets 164 (SI), 2411 (the nodes) and 55 (each mode, six values per
    node: the translations and rotations, modal mass 1, ζ), every digit."""
    out = ["    -1", "   164", f"{1:>10}{'SI':<20}{2:>10}", fortran(1.0) * 3, fortran(273.15), "    -1"]
    out += ["    -1", "  2411"]
    for n in frame.labels:
        out.append(f"{n:>10}{1:>10}{1:>10}{11:>10}")
        out.append("".join(fortran(float(x)) for x in frame.coords[n]))
    out.append("    -1")
    for r, w in enumerate(omega):
        out += ["    -1", "    55", "frame mode", "isolator project example", "NONE", "NONE", "NONE"]
        out.append("".join(f"{v:>10}" for v in (1, 2, 3, 8, 2, 6)))
        out.append("".join(f"{v:>10}" for v in (2, 4, 1, r + 1)))
        out.append("".join(fortran(v) for v in (w / (2 * math.pi), 1.0, DAMPING_RATIO, 0.0)))
        for n in frame.labels:
            if n in (11, 12, 13, 14):
                values = [0.0] * 6  # clamped
            else:
                values = [float(phi[frame.dof(n, k), r]) for k in range(6)]
                if not in_plane:
                    values[0] = values[1] = 0.0
            out.append(f"{n:>10}")
            out.append("".join(fortran(v) for v in values))
        out.append("    -1")
    path.write_text("\n".join(out) + "\n")


DESCRIPTION = """# The paper-n-per-mm preset's isolator on a steel frame (examples/frame-foundation)
name = "{name}"

[source]
radius = 0.135
height = 0.178
density = 7850.0

[joints]                  # the bottom joints are the file's nodes 1..6
top = [[0.0, 0.13, -0.37], [-0.112583, -0.065, -0.37], [0.112583, -0.065, -0.37]]

[limbs]
top_joint = [1, 2, 2, 3, 3, 3]
stiffness = [3.0e6, 1.5e6, 1.5e6, 1.0e6, 1.0e6, 1.0e6]   # N/m (Table 1 read as N/mm)
damping = [450.0, 225.0, 225.0, 150.0, 150.0, 150.0]

[foundation]
kind = "modal"
file = "{file}"
joint_nodes = [1, 2, 3, 4, 5, 6]
{modes}static_compliance = "static.csv"  # the residual flexibility of the modes left out

[excitation]
frequency = 120.0
amplitude = [1.0, 0.0, 1.0, 0.0, 1.0, 0.0]
"""


def write_all(out: Path, modes: int | None) -> Frame:
    out.mkdir(parents=True, exist_ok=True)
    frame = Frame()
    omega, phi = frame.modes()
    if modes is not None:
        omega, phi = omega[:modes], phi[:, :modes]
    write_unv(out / "frame.unv", frame, omega, phi)
    write_unv(out / "frame-z.unv", frame, omega, phi, in_plane=False)
    g = frame.static_compliance()
    rows = ["# the frame's static compliance at the joints, m/N: x, y, z of A1, then A2, ..."]
    rows += [", ".join(repr(float(v)) for v in row) for row in g]
    (out / "static.csv").write_text("\n".join(rows) + "\n")
    kept = "" if modes is None else f"modes = {modes}\n"
    for name, file in (("frame", "frame.unv"), ("frame-z", "frame-z.unv")):
        (out / f"{name}.toml").write_text(DESCRIPTION.format(name=name, file=file, modes=kept))
    # frame-z: the same frame without its in-plane motion, the in-plane
    # part of the residual left out as well
    gz = np.zeros_like(g)
    gz[2::3, 2::3] = g[2::3, 2::3]
    rows = ["# the frame's transverse static compliance at the joints (in-plane rows left out), m/N"]
    rows += [", ".join(repr(float(v)) for v in row) for row in gz]
    (out / "static-z.csv").write_text("\n".join(rows) + "\n")
    text = (out / "frame-z.toml").read_text().replace('"static.csv"', '"static-z.csv"')
    (out / "frame-z.toml").write_text(text)
    return frame


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--modes", type=int, default=None)
    a = ap.parse_args()
    frame = write_all(a.out, a.modes)
    omega, _ = frame.modes()
    f = omega / (2 * math.pi)
    print(f"frame: {len(frame.labels)} nodes, {frame.K.shape[0]} free degrees of freedom; "
          f"lowest modes {', '.join(f'{x:.1f}' for x in f[:6])} Hz; files in {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
