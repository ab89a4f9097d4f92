"""Typed results of the report's steps, and the rendered section.

Each step of `jaxhsv.report.reproduce` computes one of the results below (numbers with named
fields; units in the field docs) and a render function turns it into a `Section` (text, tables,
figures). The summary reads the results by attribute; ``data()`` gives the JSON form that
``results.json`` carries under ``sections.NAME.data``.
"""

import dataclasses
from typing import Any

import numpy as np


def _rad2deg(x):
    return float(np.degrees(np.asarray(x)))


def _c(z):
    z = complex(z)
    return [z.real, z.imag]


@dataclasses.dataclass(frozen=True)
class Section:
    """One rendered report section.

    ``text``: Markdown paragraph under the heading; ``blocks``: ("h3", text), ("text", text) or
    ("table", header, rows) in order; ``rows``: comparison rows (dicts: quantity, paper, jaxhsv,
    note); ``table``: (header, rows) after them; ``figures``: (path, caption, alt). A field left
    None is absent from results.json.
    """

    title: str
    text: str | None = None
    blocks: list | None = None
    rows: list | None = None
    table: tuple | None = None
    figures: list = dataclasses.field(default_factory=list)


@dataclasses.dataclass(frozen=True)
class TrimRecord:
    """One trim at Mach 8, 85,000 ft (Table 7's condition)."""

    converged: bool
    result: int  #: the solver's result code
    message: str  #: the trim's own words (why it did not converge, if it did not)
    alpha_deg: float  #: angle of attack [deg]
    delta_e_deg: float  #: elevator deflection [deg]
    phi: float  #: fuel equivalence ratio [-]
    eta: np.ndarray  #: modal coordinates [(slug·ft)^½] in the model's own normalisation
    residual_norm: float  #: trim residual norm [-]

    @classmethod
    def of(cls, tr):
        return cls(
            converged=bool(np.asarray(tr.converged)),
            result=int(np.asarray(tr.result)),
            message=tr.message(),
            alpha_deg=_rad2deg(tr.alpha),
            delta_e_deg=_rad2deg(tr.delta_e),
            phi=float(tr.phi),
            eta=np.asarray(tr.eta),
            residual_norm=float(tr.residual_norm),
        )

    def data(self):
        return {
            "converged": self.converged,
            "result": self.result,
            "message": self.message,
            "alpha_deg": self.alpha_deg,
            "delta_e_deg": self.delta_e_deg,
            "phi": self.phi,
            "eta": self.eta.tolist(),
            "residual_norm": self.residual_norm,
        }


@dataclasses.dataclass(frozen=True)
class VehicleResult:
    """The vehicle every step uses."""

    name: str  #: 'calibrated', 'literature' or the user's vehicle spec
    vehicle: Any  #: `jaxhsv.vehicle.Vehicle` (drawn by the render)
    trim_calibration_file: bool  #: the Table 7 trim calibration file is shipped
    omega: np.ndarray  #: ω_i [rad/s] of its structure (the beam at the vehicle's mass m)

    def data(self):
        return {"trim_calibration_file": self.trim_calibration_file}


@dataclasses.dataclass(frozen=True)
class ConsistencyRow:
    """The paper's Table 7 η times one beam's end slopes, for one choice of mode signs."""

    signs: tuple  #: s_i = ±1: the paper's mode i is s_i·√μ·φ_i
    delta_tau_deg: dict  #: normalisation -> (Δτ1, Δτ2) [deg]
    ratio: dict  #: normalisation -> |Δτ2/Δτ1| [-]
    ratio_vehicle_beam: float  #: |Δτ2/Δτ1| with the report vehicle's (mass-normalised) beam


@dataclasses.dataclass(frozen=True)
class EtaConsistency:
    """Can the paper's Table 7 η give its own §3.1 Δτ? (docs/structure.md, "The Δτ finding").

    With the uniform free–free beam the paper says it uses (§2.1), the paper's mode i is
    s_i·√μ·φ_i (φ_i ours, mass-normalised; one common generalised mass μ per normalisation)
    and Δτ1 = Σ s_i √μ φ_i′(0) η_i, Δτ2 = Σ s_i √μ φ_i′(L) η_i. μ cancels in |Δτ2/Δτ1|; the signs
    do not, so every sign choice is listed.
    """

    eta: np.ndarray  #: the paper's Table 7 η [its units]
    Phi1: np.ndarray  #: uniform beam's φ_i′(0), mass-normalised [(slug/ft)^−½/ft]
    Phi2: np.ndarray  #: uniform beam's φ_i′(L), mass-normalised [(slug/ft)^−½/ft]
    generalized_mass: dict  #: normalisation -> μ_i [slug/ft] of the uniform beam's modes
    rows: list  #: `ConsistencyRow` for each s with s_1 = −1 (s_1 = +1 flips both Δτ)
    paper_delta_tau_deg: tuple  #: the paper's §3.1 (Δτ1, Δτ2) [deg]

    @property
    def terms(self):
        """t_i = φ_i′(0)·η_i [rad]: the mode terms of Δτ1 (mass-normalised, s_i = +1)."""
        return self.Phi1 * self.eta

    @property
    def ratios(self):
        return [r for row in self.rows for r in row.ratio.values()]

    @property
    def ratio_range(self):
        """(min, max) of |Δτ2/Δτ1| over every sign choice and normalisation [-]."""
        return min(self.ratios), max(self.ratios)

    @property
    def ratio_bounds(self):
        """|Δτ2/Δτ1| bounds from the mode terms alone [-]: with |t1| > |t2| + |t3| (mode 1
        dominant) and end slopes of equal size and alternating sign (a symmetric beam),
        (|t1| − |t2| − |t3|)/(|t1| + |t2| − |t3|) and its inverse."""
        a, b, c = (abs(float(v)) for v in self.terms)
        lo = (a - b - c) / (a + b - c)
        return lo, 1.0 / lo

    @property
    def vehicle_beam_ratio_range(self):
        v = [row.ratio_vehicle_beam for row in self.rows]
        return min(v), max(v)

    @property
    def paper_ratio(self):
        """The paper's printed |Δτ2/Δτ1| [-]."""
        return abs(self.paper_delta_tau_deg[1] / self.paper_delta_tau_deg[0])

    def data(self):
        return {
            "beam": "uniform free-free (literature_beam)",
            "eta": self.eta.tolist(),
            "Phi1": self.Phi1.tolist(),
            "Phi2": self.Phi2.tolist(),
            "generalized_mass": {k: np.asarray(v).tolist() for k, v in
                                 self.generalized_mass.items()},
            "rows": [
                {
                    "signs": list(r.signs),
                    "delta_tau_deg": {k: list(v) for k, v in r.delta_tau_deg.items()},
                    "ratio": dict(r.ratio),
                    "ratio_vehicle_beam": r.ratio_vehicle_beam,
                }
                for r in self.rows
            ],
            "ratio_range": list(self.ratio_range),
            "vehicle_beam_ratio_range": list(self.vehicle_beam_ratio_range),
            "paper_ratio": self.paper_ratio,
        }


@dataclasses.dataclass(frozen=True)
class StructureResult:
    """Eq. 27 frequencies and eq. 28 slopes of the vehicle's beam; the Table 7 η check."""

    modes: Any  #: `jaxhsv.structure.Modes` of the vehicle's beam (drawn as Figure 3)
    omega: np.ndarray  #: ω_i [rad/s]
    Phi1: np.ndarray  #: φ_i′(0) [(slug/ft)^−½/ft]
    Phi2: np.ndarray  #: φ_i′(L) [(slug/ft)^−½/ft]
    #: Table 7 η × our slopes [deg]: mixes two normalisations, kept in results.json only
    delta_tau_table7_eta_deg: tuple
    calibrated: bool  #: the frequencies were fitted to eq. 27 (the calibrated vehicle)
    consistency: EtaConsistency

    def data(self):
        return {
            "omega": self.omega.tolist(),
            "Phi1": self.Phi1.tolist(),
            "Phi2": self.Phi2.tolist(),
            "delta_tau_deg": list(self.delta_tau_table7_eta_deg),
            "table7_eta_consistency": self.consistency.data(),
        }


@dataclasses.dataclass(frozen=True)
class AeroResult:
    """Figures 4-6 at Mach 8, 85,000 ft."""

    vehicle: Any  #: the vehicle the sweeps ran on (the figures redraw from the data)
    figure4_5: dict  #: `jaxhsv.plotting.aero.figure4_5_data`: L, D [lbf/ft] vs α [deg]
    figure6: dict  #: `figure6_data`: T [lbf/ft] vs Δτ1 [deg]
    figure6_summary: dict  #: `figure6_summary` (peak, trend, text)
    negative_inviscid_drag: dict  #: `negative_drag_note`
    alpha_deg: float  #: the sweep's α nearest Table 7's [deg]
    viscous_drag_share: float  #: (D_viscous − D_inviscid)/D_viscous there [-]
    flexible_lift_change: float  #: |L_flex − L_rigid|/|L_rigid| there [-]
    flexible_drag_change: float  #: |D_flex − D_rigid|/|D_rigid| there [-]
    figure6_trim_point: tuple | None  #: (Δτ1 [deg], T [lbf/ft]) at the FPM's own trim

    def data(self):
        return {
            "figure4_5": self.figure4_5,
            "figure6": self.figure6,
            "figure6_summary": self.figure6_summary,
            "negative_inviscid_drag": self.negative_inviscid_drag,
            "viscous_drag_share": self.viscous_drag_share,
            "flexible_lift_change": self.flexible_lift_change,
            "flexible_drag_change": self.flexible_drag_change,
            "figure6_trim_point": self.figure6_trim_point,
        }


@dataclasses.dataclass(frozen=True)
class FitResult:
    """Tables 2-6 refitted from a database of the physics-based model."""

    model: Any  #: the `PhysicsModel` sampled (the fit figures evaluate it)
    coefficients_set: Any  #: the fitted `CoefficientSet`
    database: Any  #: the sampled database
    n_samples: int
    n_invalid: int
    sign_agreement: dict  #: force (and 'overall') -> share of terms with the paper's sign [-]
    quality: dict  #: force -> fit statistics (`jaxhsv.fitting.compare`)
    coefficients: dict  #: force -> per-term rows, fitted vs paper

    def data(self):
        return {
            "n_samples": self.n_samples,
            "n_invalid": self.n_invalid,
            "sign_agreement": self.sign_agreement,
            "quality": self.quality,
            "coefficients": self.coefficients,
        }


@dataclasses.dataclass(frozen=True)
class TrimResult:
    """Table 7: the trims of the FPM, the fitted COM (when fitted) and the printed COM."""

    fpm: TrimRecord
    fitted_com: TrimRecord | None
    paper_com: TrimRecord
    fpm_calibrated: bool  #: the FPM's α, δe, φ were calibrated to Table 7

    def data(self):
        d = {"fpm": self.fpm.data()}
        if self.fitted_com is not None:
            d["fitted_com"] = self.fitted_com.data()
        d["paper_com"] = self.paper_com.data()
        return d


@dataclasses.dataclass(frozen=True)
class LinearRecord:
    """One model linearised at its Table 7 trim."""

    label: str  #: 'FPM' or 'fitted COM'
    ss: Any  #: the `StateSpace` (the pole-zero figure reads it)
    poles: np.ndarray  #: complex [1/s]
    zeros_delta_e_to_V: np.ndarray  #: transmission zeros δe → V, complex [1/s]
    modes: list  #: `jaxhsv.analysis.Mode` (name, eigenvalues [1/s], frequency [rad/s], ...)
    fd_max_rel_diff: float  #: largest relative AD-vs-central-difference difference of A, B

    @property
    def rhp_zero(self):
        return bool(np.any(self.zeros_delta_e_to_V.real > 0))

    def mode(self, name):
        return next((m for m in self.modes if m.name == name), None)

    @property
    def flex_modes(self):
        return [self.mode(f"flex{i}") for i in (1, 2, 3)]

    def data(self):
        return {
            "label": self.label,
            "poles": [_c(v) for v in self.poles],
            "zeros_delta_e_to_V": [_c(v) for v in self.zeros_delta_e_to_V],
            "modes": [m.to_dict() for m in self.modes],
            "fd_max_rel_diff": self.fd_max_rel_diff,
            "rhp_zero": self.rhp_zero,
        }


@dataclasses.dataclass(frozen=True)
class StabilityResult:
    """Section 4: the linearisations; ``failed`` names a model whose trim did not converge."""

    linear: dict  #: 'fpm' / 'com' -> `LinearRecord`
    failed: dict  #: 'fpm' / 'com' -> the trim's message

    def data(self):
        out = {}
        for key in ("fpm", "com"):
            if key in self.linear:
                out[key] = self.linear[key].data()
            elif key in self.failed:
                out[key] = {"error": "trim did not converge: " + self.failed[key]}
        return out


@dataclasses.dataclass(frozen=True)
class ParkerResult:
    """Parker's published rigid COM trimmed and linearised (an independent code check)."""

    trim: TrimRecord
    poles: np.ndarray  #: complex [1/s]
    zeros_delta_e_to_gamma: np.ndarray  #: complex [1/s]
    modes: list  #: `jaxhsv.analysis.Mode`
    sp_unstable: float | None  #: the unstable short-period pole [1/s]
    sp_stable: float | None  #: the stable short-period pole [1/s]
    rhp_zero_gamma: float | None  #: the largest real RHP zero δe → γ [1/s]

    def data(self):
        return {
            "trim": self.trim.data(),
            "poles": [_c(v) for v in self.poles],
            "zeros_delta_e_to_gamma": [_c(v) for v in self.zeros_delta_e_to_gamma],
            "modes": [m.to_dict() for m in self.modes],
        }


@dataclasses.dataclass(frozen=True)
class MisprintsResult:
    """The paper's misprints: (where, paper prints, jaxhsv) rows."""

    misprints: list

    def data(self):
        return {"misprints": [list(r) for r in self.misprints]}


@dataclasses.dataclass(frozen=True)
class StepError:
    """A step that raised: recorded, reported, and the command fails."""

    name: str
    error: str  #: 'ExceptionType: message'
    traceback: str
