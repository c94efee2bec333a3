"""The multi-DIM isolator model from Python.

A rigid source on six spring-damper limbs (3-2-1) on a flexible foundation,
after "Mobility matrix of a weakly coupled parallel multi-DIM isolator based
on axial force solution": the limbs' axial forces (Eq. 1-11), the coupled
mobility (Eq. 22-37), input and transmitted power and the power
transmissibility (Eq. 38-39). Conventions: SI units, the global frame with z
down, axial forces positive in tension, complex amplitudes of e^{jwt}
(docs/model.md of the project).

    import isolator
    iso = isolator.Isolator.preset("paper")
    case = iso.case(120.0)             # the paper's 120 Hz case
    case.transmissibility_db           # about -35.7 dB

Everything is computed by the project's Rust model (the extension module
``isolator._core``) with the interpreter released; every object pickles, so
multiprocessing and Dask work.
"""

from __future__ import annotations

import math
import os
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _core

__all__ = ["Isolator", "Case", "Sweep", "Variants", "Study", "StudyResult", "presets", "__version__"]
__version__ = _core.version()

Changes = Mapping[str, Any]
Force = Optional[Sequence[complex]]

#: The names of a wrench's components at a point, in the model's order (Eq. 12).
WRENCH = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
#: The names of a twist's components (Eq. 13).
TWIST = ("vx", "vy", "vz", "wx", "wy", "wz")


def presets() -> list[str]:
    """The names of the shipped presets (``Isolator.preset(name)``)."""
    return list(_core.presets())


def _plain(value: Any) -> Any:
    """A change's value as TOML holds it: numpy scalars and arrays as
    Python numbers and lists."""
    if isinstance(value, (np.ndarray, np.generic)):
        return value.tolist()
    return value


def _items(changes: Changes, where: str) -> list[tuple[str, Any]]:
    if not isinstance(changes, Mapping):
        raise ValueError(
            f"{where}: expected a dict of dotted TOML paths to values "
            f"(e.g. {{'limbs.stiffness': [...]}}), got {type(changes).__name__}"
        )
    out = []
    for key, value in changes.items():
        if not isinstance(key, str):
            raise ValueError(f"{where}: a key is a dotted TOML path (a str), got {key!r}")
        out.append((key, _plain(value)))
    return out


def _frequencies(frequencies_hz: Any) -> np.ndarray:
    f = np.asarray(frequencies_hz)
    if f.dtype.kind not in "iuf":
        raise ValueError(f"frequencies_hz: expected real numbers (Hz), got an array of {f.dtype}")
    f = np.ascontiguousarray(f, dtype=np.float64)
    if f.ndim == 0:
        f = f.reshape(1)
    if f.ndim != 1:
        raise ValueError(f"frequencies_hz: expected a 1-D array of frequencies, got shape {f.shape}")
    return f


def _force(force: Force) -> Optional[list[complex]]:
    if force is None:
        return None
    a = np.asarray(force)
    if a.dtype.kind not in "iufc":
        raise ValueError(f"force: expected six numbers [Fx, Fy, Fz, Mx, My, Mz] (N, N m), got {force!r}")
    a = a.astype(np.complex128).ravel()
    return [complex(z) for z in a]


def _threads(threads: Optional[int]) -> Optional[int]:
    if threads is None:
        return None
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)):
        raise ValueError(f"threads: expected a whole number of threads (or None: all cores), got {threads!r}")
    if threads < 1:
        raise ValueError(f"threads: must be >= 1 (or None: all cores), got {threads}")
    return int(threads)


class Isolator:
    """One isolator: its description (the TOML of docs/configuration.md)
    and the model assembled from it.

    Make one with :meth:`preset`, :meth:`from_file` or :meth:`from_toml`;
    :meth:`replace` gives a changed copy. An ``Isolator`` never changes.
    """

    __slots__ = ("_core",)

    def __init__(self, core: "_core.Model") -> None:
        if not isinstance(core, _core.Model):
            raise TypeError("use Isolator.preset, Isolator.from_file or Isolator.from_toml")
        self._core = core

    # --- making one -----------------------------------------------------
    @classmethod
    def preset(cls, name: str = "paper") -> "Isolator":
        """A shipped preset: ``"paper"`` (the paper's Table 1 and §3 case as
        the project reads it) or another of :func:`presets`."""
        return cls(_core.Model(_core.preset_text(name), f"preset {name}"))

    @classmethod
    def from_file(cls, path: Union[str, os.PathLike]) -> "Isolator":
        """The description in the TOML file ``path`` (a tabulated
        foundation's file is found relative to it)."""
        return cls(_core.Model.from_file(os.fspath(path)))

    @classmethod
    def from_toml(cls, text: str, base_dir: Union[str, os.PathLike, None] = None) -> "Isolator":
        """The description in ``text``; ``base_dir`` resolves relative file
        names (a tabulated foundation)."""
        if not isinstance(text, str):
            raise ValueError(f"text: expected the TOML as a str, got {type(text).__name__}")
        return cls(_core.Model(text, "TOML text", None if base_dir is None else os.fspath(base_dir)))

    def to_toml(self) -> str:
        """The description as TOML (what was read, with the changes of
        :meth:`replace` written in; comments kept)."""
        return self._core.text

    @property
    def config(self) -> dict:
        """The description as a dict of its TOML tables (a fresh copy)."""
        return self._core.config()

    @property
    def name(self) -> str:
        """The description's ``name``."""
        return self._core.name

    def replace(self, changes: Changes) -> "Isolator":
        """A new isolator: this one with ``changes`` (dotted paths of the
        TOML to values as TOML writes them: ``{"limbs.stiffness": [...],
        "foundation.loss_factor": 0.05, "limbs.damping[2]": 300.0}``; indices
        are 0-based; ``None`` removes a key, so that it takes its default; a
        dict for a table replaces the table, ``{"foundation": {"kind":
        "rigid"}}``) applied and validated as a file would be. Errors name
        the key and the reason (ValueError). This one is unchanged."""
        return Isolator(self._core.replace(_items(changes, "changes")))

    # --- results ----------------------------------------------------------
    def case(self, frequency_hz: float, force: Force = None) -> "Case":
        """The harmonic case at ``frequency_hz`` (Hz) under the wrench
        ``force = [Fx, Fy, Fz, Mx, My, Mz]`` at the source's centre of mass
        (N, N m; complex for phases; ``None``: the description's
        excitation), solved by the coupling of Eq. 29-36, its powers by
        Eq. 38-39."""
        if isinstance(frequency_hz, bool) or not isinstance(frequency_hz, (int, float, np.integer, np.floating)):
            raise ValueError(f"frequency_hz: expected a number (Hz), got {frequency_hz!r}")
        return Case(self._core.case(float(frequency_hz), _force(force)))

    def sweep(self, frequencies_hz: Any, force: Force = None, threads: Optional[int] = None) -> "Sweep":
        """The case at every frequency of ``frequencies_hz`` (Hz, 1-D), on
        ``threads`` threads (``None``: all cores)."""
        return Sweep(self._core.sweep(_frequencies(frequencies_hz), _force(force), _threads(threads)))

    def mobility(self, frequencies_hz: Any) -> np.ndarray:
        """The coupled mobility Γ of Eq. 37, ``[v_S; v_C] = Γ [F_S; F_C]``, at
        each frequency: complex, shape (n, 12, 12), (frequency, output,
        input); rows and columns the source's six DOFs at its centre of mass,
        then the six joints' transverse DOFs (docs/frf.md) — on a modal
        foundation x, y, z of each joint: shape (n, 24, 24)."""
        return self._core.mobility(_frequencies(frequencies_hz))

    def frf(self, frequencies_hz: Any) -> dict:
        """The mobilities ``isolator frf`` writes (docs/frf.md), as arrays:
        ``coupled`` Γ (n, 12, 12, Eq. 37), ``source`` α = Y_S (n, 6, 6,
        Eq. 22), ``limbs`` β (n, 6: a spring-damper's ė_i/f_i, a rod's point
        mobility β11, Eq. 27), ``limbs_transfer`` (n, 6: a rod's β12, NaN for
        a spring-damper), ``foundation`` γ with the joint masses (n, 6, 6,
        Eq. 28), ``rod`` (which limbs are rods) and ``frequency``. On a modal
        foundation the joints have x, y and z: ``coupled`` is (n, 24, 24),
        ``foundation`` γ₃ (n, 18, 18), x, y, z of A1 first."""
        return self._core.frf(_frequencies(frequencies_hz))

    def static(self) -> dict:
        """The static state under the source's weight on a rigid base, with
        the keys of ``isolator static --json``: ``axial_force`` (Eq. 11),
        ``limb_strain``, ``source_deflection``, ``stiffness``, ``stable``, …"""
        return self._core.statics()

    def modes(self) -> dict:
        """The natural frequencies, with the keys of ``isolator modes
        --json``: ``plate_modes``, ``plate_with_joint_masses_hz``,
        ``foundation_modes`` (a modal foundation's kept modes), ``coupled``
        (each pole with its energy shares and name) and ``preload``."""
        return self._core.modes()

    def statespace(self) -> dict:
        """The linear time-domain model ``dx/dt = A x + B u, y = C x + D u``
        (docs/model.md §5): ``A``, ``B``, ``C``, ``D`` as float arrays and
        the names of ``states``, ``inputs`` and ``outputs``."""
        return self._core.statespace()

    def sweep_variants(
        self,
        changes: Sequence[Changes],
        frequencies_hz: Any,
        force: Force = None,
        threads: Optional[int] = None,
        client: Any = None,
    ) -> "Variants":
        """The powers and T_P of many designs on one frequency grid:
        ``changes`` is a list of dicts as for :meth:`replace`, one per
        variant. What a variant does not change is assembled once (the
        plate's modes, the foundation's mobility per frequency; for a
        variant of the massless limbs' ``stiffness`` and ``damping`` alone,
        everything but the springs: one 6 x 6 elimination per frequency,
        within round-off of ``replace(c).sweep(f)``, docs/model.md 4.3);
        the variants run on ``threads`` threads (``None``: all cores) with
        the interpreter released, or, with a ``dask.distributed``
        ``client``, in chunks on its workers. The numbers do not depend on
        how the work is split. Powers in W (Eq. 38-39), T_P = P_out/P_in."""
        if isinstance(changes, Mapping) or not isinstance(changes, Iterable):
            raise ValueError("changes: expected a list of dicts, one per variant")
        items = [_items(c, f"changes[{i}]") for i, c in enumerate(changes)]
        f = _frequencies(frequencies_hz)
        wrench = _force(force)
        if client is None:
            data = self._core.sweep_variants(items, f, wrench, _threads(threads))
        else:
            data = _on_cluster(
                client, self._core.text, self._core.origin, self._core.base_dir, items, f, wrench, _threads(threads)
            )
        return Variants(data, [dict(c) for c in items])

    # --- Python's protocols ---------------------------------------------
    def __reduce__(self):
        c = self._core
        return (_restore, (c.text, c.origin, c.base_dir))

    def __repr__(self) -> str:
        return f"<Isolator {self.name!r}: {self._core.summary()}>"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Isolator) and self.to_toml() == other.to_toml()

    def __hash__(self) -> int:
        return hash(self.to_toml())


def _restore(text: str, origin: str, base_dir: Optional[str]) -> Isolator:
    return Isolator(_core.Model(text, origin, base_dir))


def _variant_chunk(text, origin, base_dir, items, f, wrench, threads):
    """One chunk of a study on a worker: the base assembled there."""
    return _core.Model(text, origin, base_dir).sweep_variants(items, f, wrench, threads)


def _on_cluster(client, text, origin, base_dir, items, f, wrench, threads) -> dict:
    """The variants in chunks on a Dask cluster, gathered in order."""
    workers = max(1, sum(client.nthreads().values()))
    n = len(items)
    size = max(1, math.ceil(n / (4 * workers)))
    chunks = [items[i : i + size] for i in range(0, n, size)] or [[]]
    futures = [
        client.submit(_variant_chunk, text, origin, base_dir, c, f, wrench, threads, pure=False) for c in chunks
    ]
    parts = client.gather(futures)
    keys = ("power_in", "power_out", "power_dissipated", "transmissibility")
    out = {"frequency": parts[0]["frequency"]}
    for k in keys:
        out[k] = np.concatenate([p[k] for p in parts], axis=0) if n else np.zeros((0, f.size))
    return out


def _db(t: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(t > 0, 10.0 * np.log10(np.where(t > 0, t, 1.0)), np.nan)


class _Result:
    """What the result classes share: made from the extension's dict by
    their slots, pickled as the dict of their slots."""

    __slots__ = ()

    def __init__(self, data: Mapping[str, Any]) -> None:
        for k in self.__slots__:
            setattr(self, k, data[k])

    def __getstate__(self):
        return {k: getattr(self, k) for k in self.__slots__}

    def __setstate__(self, state):
        for k in self.__slots__:
            setattr(self, k, state[k])


class Case(_Result):
    """One harmonic case (the quantities of ``isolator case --json``).

    Attributes: ``frequency`` (Hz); ``force`` F_S, ``axial_force`` f (Eq. 31,
    top of each limb, + in tension, N), ``source_velocity`` v_S at the centre
    of mass (Eq. 32: vx, vy, vz in m/s, then ωx, ωy, ωz in rad/s),
    ``joint_velocity`` v_C (Eq. 33, transverse, +z down, m/s), ``joint_force``
    F_C on the foundation (Eq. 34, N), ``transmitted`` the resultant wrench on
    the foundation about the centre of mass: complex arrays of shape (6,) —
    on a modal foundation, whose joints move in three directions,
    ``joint_velocity`` and ``joint_force`` are (6, 3): x, y, z of each joint,
    the force the limb's full ``f_i S_i``;
    ``power_in`` (Eq. 38), ``power_out`` (Eq. 39), ``power_dissipated`` (W)
    and ``transmissibility`` T_P = P_out/P_in: floats.
    """

    __slots__ = (
        "frequency",
        "force",
        "axial_force",
        "source_velocity",
        "joint_velocity",
        "joint_force",
        "transmitted",
        "power_in",
        "power_out",
        "power_dissipated",
        "transmissibility",
    )

    @property
    def transmissibility_db(self) -> float:
        """10 log10 T_P (NaN where T_P <= 0: a foundation that takes no power)."""
        t = self.transmissibility
        return 10.0 * math.log10(t) if t > 0 else math.nan

    @property
    def force_transmissibility(self) -> np.ndarray:
        """|W_C,k| / |F_S,k| per direction (Fx … Mz), NaN where F_S,k = 0."""
        f = np.abs(self.force)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(f > 0, np.sqrt(self.transmitted.real**2 + self.transmitted.imag**2) / np.where(f > 0, f, 1), np.nan)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Case) and all(np.array_equal(getattr(self, k), getattr(other, k)) for k in self.__slots__)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (
            f"<Case {self.frequency:g} Hz: P_in = {self.power_in:.4e} W, P_out = {self.power_out:.4e} W, "
            f"P_diss = {self.power_dissipated:.4e} W, T_P = {self.transmissibility:.4e} ({self.transmissibility_db:.2f} dB)>"
        )


class Sweep(_Result):
    """A frequency sweep: the quantities of :class:`Case` as arrays over
    frequency — ``frequency``, the powers and ``transmissibility`` of shape
    (n,), the complex amplitudes of shape (n, 6), the joints' (n, 6, 3) on a
    modal foundation (the table's ``v_C``, ``F_C`` columns are then their
    z components) — and the other columns of
    ``isolator sweep``: ``transmitted`` (n, 6, the resultant on the
    foundation, complex; the CSV's ``|W_C …|`` are its moduli) and
    ``force_transmissibility`` (n, 6, NaN in a direction not excited).
    :meth:`to_pandas` gives the CSV's table."""

    __slots__ = (
        "frequency",
        "force",
        "power_in",
        "power_out",
        "power_dissipated",
        "transmissibility",
        "axial_force",
        "source_velocity",
        "joint_velocity",
        "joint_force",
        "transmitted",
        "force_transmissibility",
        "columns",
        "table",
    )

    @property
    def transmissibility_db(self) -> np.ndarray:
        """10 log10 T_P, NaN where T_P <= 0."""
        return _db(self.transmissibility)

    def __len__(self) -> int:
        return len(self.frequency)

    def to_pandas(self):
        """The table of ``isolator sweep --csv`` as a pandas DataFrame: the
        same columns with the same names and numbers (moduli, phases in
        degrees, |W_C|, T_F of the excited directions). Needs pandas
        (``pip install isolator[pandas]``)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Sweep.to_pandas needs pandas: pip install 'isolator[pandas]'") from e
        return pd.DataFrame(self.table, columns=list(self.columns))

    def __repr__(self) -> str:
        n = len(self)
        if n == 0:
            return "<Sweep of 0 frequencies>"
        k = int(np.nanargmax(self.transmissibility))
        return (
            f"<Sweep of {n} frequencies, {self.frequency[0]:g}-{self.frequency[-1]:g} Hz: "
            f"largest T_P {self.transmissibility[k]:.4e} at {self.frequency[k]:g} Hz>"
        )


class Variants(_Result):
    """A variant study: ``power_in``, ``power_out``, ``power_dissipated``
    (W) and ``transmissibility`` as (variants, frequencies) arrays over the
    grid ``frequency``; ``changes`` the variants' changes as given."""

    __slots__ = ("frequency", "power_in", "power_out", "power_dissipated", "transmissibility", "changes")

    def __init__(self, data: Mapping[str, Any], changes: list) -> None:
        super().__init__({**data, "changes": changes})

    @property
    def transmissibility_db(self) -> np.ndarray:
        """10 log10 T_P, NaN where T_P <= 0."""
        return _db(self.transmissibility)

    def __len__(self) -> int:
        return self.power_in.shape[0]

    def to_pandas(self):
        """One row per variant and frequency (long form): ``variant``,
        ``frequency``, the powers, ``transmissibility``. Needs pandas."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover
            raise ImportError("Variants.to_pandas needs pandas: pip install 'isolator[pandas]'") from e
        v, n = self.power_in.shape
        return pd.DataFrame(
            {
                "variant": np.repeat(np.arange(v), n),
                "frequency": np.tile(self.frequency, v),
                "power_in": self.power_in.ravel(),
                "power_out": self.power_out.ravel(),
                "power_dissipated": self.power_dissipated.ravel(),
                "transmissibility": self.transmissibility.ravel(),
            }
        )

    def __repr__(self) -> str:
        v, n = self.power_in.shape
        if v == 0 or n == 0:
            return f"<Variants: {v} variants on {n} frequencies>"
        mean = np.nanmean(self.transmissibility_db, axis=1)
        best = int(np.nanargmin(mean)) if np.isfinite(mean).any() else 0
        return (
            f"<Variants: {v} variants on {n} frequencies ({self.frequency[0]:g}-{self.frequency[-1]:g} Hz); "
            f"lowest mean T_P {mean[best]:.2f} dB: variant {best}>"
        )


class Study:
    """A design study (docs/studies.md): Monte-Carlo tolerances or a grid
    over any values of an isolator's TOML, each variant judged by metrics
    (band means of T_P in dB and of P_out in W, the static deflection in m,
    the strain, the stability with the preload, the first natural frequency
    in Hz) and constraints. The same study as ``isolator study``: the same
    rows, summary and best design, bit for bit."""

    __slots__ = ("_core",)

    def __init__(self, core: "_core.Study") -> None:
        self._core = core

    @classmethod
    def from_file(cls, path: Union[str, os.PathLike]) -> "Study":
        """Reads a study file; its ``isolator`` path is relative to it."""
        return cls(_core.Study.from_file(os.fspath(path)))

    @classmethod
    def from_toml(cls, text: str, base_dir: Union[str, os.PathLike, None] = None) -> "Study":
        """Reads a study from its TOML; ``base_dir`` resolves its isolator's path."""
        return cls(_core.Study(text, "<toml>", None if base_dir is None else os.fspath(base_dir)))

    def __len__(self) -> int:
        return len(self._core)

    def run(self, threads: Optional[int] = None, client: Any = None) -> "StudyResult":
        """Evaluates every variant: on ``threads`` threads (``None``: all
        cores) with the interpreter released, or, with a
        ``dask.distributed`` ``client``, in ranges on its workers (each
        reads the study there). The rows do not depend on how the work is
        split. Ctrl-C (KeyboardInterrupt) stops a study in-process within
        about a second; nothing is kept."""
        import time

        started = time.perf_counter()
        n = len(self._core)
        t = _threads(threads)
        c = self._core
        if c.optimises():
            evaluate = None if client is None else (lambda first, values: _on_workers(client, c, first, values, t))
            part = c.optimise(t, evaluate)
            summary, best = c.finish(
                part["numbers"], part["reasons"], time.perf_counter() - started, False, part["history"], part["converged"]
            )
            return StudyResult._of(c.columns(), part["numbers"], list(part["reasons"]), summary, best)
        if client is None:
            part = self._core.rows(0, n, t)
            numbers, reasons = part["numbers"], list(part["reasons"])
        else:
            workers = max(1, sum(client.nthreads().values()))
            size = max(1, math.ceil(n / (4 * workers)))
            futures = [
                client.submit(_study_rows, c.text, c.origin, c.base_dir, i, min(n, i + size), t, pure=False)
                for i in range(0, n, size)
            ]
            parts = client.gather(futures)
            numbers = np.concatenate([p["numbers"] for p in parts], axis=0)
            reasons = [r for p in parts for r in p["reasons"]]
        summary, best = c.finish(numbers, reasons, time.perf_counter() - started)
        return StudyResult._of(c.columns(), numbers, reasons, summary, best)

    def __reduce__(self):
        c = self._core
        return (_restore_study, (c.text, c.origin, c.base_dir))

    def __repr__(self) -> str:
        return repr(self._core)


def _restore_study(text: str, origin: str, base_dir: Optional[str]) -> Study:
    return Study(_core.Study(text, origin, base_dir))


def _study_rows(text, origin, base_dir, start, stop, threads):
    """One range of a study's variants on a worker: the study read there."""
    return _core.Study(text, origin, base_dir).rows(start, stop, threads)


def _study_rows_of(text, origin, base_dir, first, values, threads):
    """Some of an optimiser's generation on a worker: the study read there."""
    return _core.Study(text, origin, base_dir).rows_of(first, values, threads)


def _on_workers(client, core, first, values, threads) -> dict:
    """One generation of the optimiser in chunks on a Dask cluster, in order."""
    workers = max(1, sum(client.nthreads().values()))
    n = values.shape[0]
    size = max(1, math.ceil(n / workers))
    futures = [
        client.submit(
            _study_rows_of, core.text, core.origin, core.base_dir, first + i, values[i : i + size], threads, pure=False
        )
        for i in range(0, n, size)
    ]
    parts = client.gather(futures)
    return {
        "numbers": np.concatenate([p["numbers"] for p in parts], axis=0),
        "reasons": [r for p in parts for r in p["reasons"]],
    }


class StudyResult:
    """What a study gives: ``variants``, the table by column (``index``,
    each varied value, each metric, ``feasible``: float64 arrays;
    ``reason``: a list, ``None`` where feasible); ``summary``, the dict of
    ``summary.json``; ``best``, the best design as an :class:`Isolator`
    (``None`` without ``[run] minimise`` or a feasible variant)."""

    __slots__ = ("variants", "summary", "best")

    def __init__(self, variants: dict, summary: dict, best: Optional[Isolator]) -> None:
        self.variants = variants
        self.summary = summary
        self.best = best

    @classmethod
    def _of(cls, columns, numbers, reasons, summary, best) -> "StudyResult":
        variants = {name: numbers[:, k].copy() for k, name in enumerate(columns)}
        variants["reason"] = list(reasons)
        return cls(variants, summary, None if best is None else Isolator.from_toml(best))

    def __len__(self) -> int:
        return len(self.variants["index"])

    def to_pandas(self):
        """The variants' table as a DataFrame. Needs pandas."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover
            raise ImportError("StudyResult.to_pandas needs pandas: pip install 'isolator[pandas]'") from e
        return pd.DataFrame(self.variants)

    def __getstate__(self):
        return (self.variants, self.summary, self.best)

    def __setstate__(self, state):
        self.variants, self.summary, self.best = state

    def __repr__(self) -> str:
        feasible = int(np.sum(self.variants["feasible"])) if len(self) else 0
        return f"<StudyResult: {len(self)} variants, {feasible} feasible{'' if self.best is None else ', best found'}>"
