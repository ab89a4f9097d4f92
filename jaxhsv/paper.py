"""The paper's reference numbers (public: ``jaxhsv.paper``): every number the paper prints that
the library uses, one copy only, each named by its equation, section or table.

"The paper" is *Modeling and Analysis of an Air-Breathing Flexible Hypersonic Vehicle*
(docs/contract.md). Values are copied digit for digit
as printed; units are the paper's unless a name says otherwise (Table 1 is stored in internal
units, rad, because sampling designs and fit ranges use it directly). Modules import from here
instead of retyping a number; tests keep their own literal copies on purpose, as an independent
transcription.

The misprints and inconsistencies of the printed tables are not fixed here; they are listed beside
the values (``TABLE6_DROPPED``) and handled where the tables are used (``jaxhsv.models.com``).

Also here, clearly separated: Parker et al. (2007) published values [parker] that the report and
the tests use as an independent check (``PARKER``). They are not the paper's numbers.

docs/contract.md §13 lists what this module holds. Treat the values as read-only (they are
plain Python floats, tuples and dicts, so no JAX array exists at import time).
"""

from . import units


__all__ = [
    "DELTA_TAU_DEG",
    "FITTING_ERRORS",
    "OMEGA",
    "PARKER",
    "R2_ABOVE",
    "TABLE1",
    "TABLE2",
    "TABLE3",
    "TABLE4",
    "TABLE5",
    "TABLE6",
    "TABLE6_DROPPED",
    "TABLE7",
    "TABLES_2_6",
]


# ------------------------------------------------------------------------------------- §3.1
#: Eq. 27: the first three natural frequencies of the flexible structure [rad/s].
OMEGA = (19.7437, 47.7851, 94.8203)

#: §3.1, after eq. 28: fore-body and aft-body deflections Delta tau_1, Delta tau_2 [deg] at the
#: Table 7 generalised coordinates ("we assume that the generalized coordinates are constant").
DELTA_TAU_DEG = (-2.3835, 0.7047)


# ------------------------------------------------------------------------------------- Table 1
#: Table 1: the variable ranges of the curve fits (V ft/s, angles rad, eta in
#: ft*slug^0.5, eta_dot per s). Order matters: sampling designs follow it.
TABLE1 = {
    "V": (7500.0, 11000.0),
    "alpha": (-5.0 * units.DEG, 5.0 * units.DEG),
    "delta_e": (-10.0 * units.DEG, 10.0 * units.DEG),
    "phi": (0.05, 1.5),
    "eta1": (-0.3, 0.4),
    "eta2": (-0.03, 0.04),
    "eta3": (-0.003, 0.004),
    "eta_dot1": (-3.0, 4.0),
    "eta_dot2": (-0.3, 0.4),
    "eta_dot3": (-0.03, 0.04),
}


# ---------------------------------------------------------------------------------- Tables 2-6
# Coefficients of eq. 30 as printed, keyed by the term names of ``jaxhsv.fitting.terms`` ("1" is
# the constant C^0; a row's key is the printed coefficient's superscript, e.g. C_L^{alpha}). Variables in Mach, rad and ft*slug^0.5. Row order: the paper's reading order.

#: Table 2: the coefficients of fits for the lift, C_L.
TABLE2 = {
    "Ma": -0.00578253,
    "alpha": 5.84425,
    "delta_e": 0.755975,
    "eta1": -0.0522466,
    "eta3": -0.0954033,
    "eta_dot2": -0.00413381,
    "1": 0.0621356,
}

#: Table 3: the coefficients of fits for the drag, C_D.
TABLE3 = {
    "Ma": 0.0201306,
    "alpha": 0.203794,
    "delta_e": 0.0325529,
    "eta1": 0.0025028,
    "eta3": 0.00496105,
    "Ma*alpha": -0.0241477,
    "Ma*delta_e": -0.00383177,
    "alpha*delta_e": 1.98468,
    "alpha^2": 7.72588,
    "delta_e^2": 0.945984,
    "1": -0.109122,
}

#: Table 4: the coefficients of fits for the thrust, C_T (as printed; not consistent with the
#: other tables, see ``jaxhsv.models.com.paper_coefficients``).
TABLE4 = {
    "Ma": 0.0059,
    "alpha": -0.4255,
    "phi": -0.7297,
    "alpha^3*phi": 0.0081,
    "alpha^2*phi": 0.01,
    "alpha*phi": 0.0157,
    "Ma*phi": -126.8976,
    "eta1": 132.3165,
    "eta2": -9.3163,
    "eta3": 0.1239,
    "1": -0.0429,
}

#: Table 5: the coefficients of fits for the pitching moment, C_M (the row "C_M^{eta1}" is
#: printed in eq. 30 without its eta1 and read as C_M^{eta1} * eta1).
TABLE5 = {
    "Ma": 0.52405,
    "alpha": 31.7904,
    "delta_e": -25.1464,
    "eta1": -0.325935,
    "eta_dot2": -0.116657,
    "eta_dot3": -0.0868456,
    "1": -0.887385,
}

#: Table 6: the coefficients of fits for the generalised forces C_N1, C_N2, C_N3. For C_N2 the
#: first of the two printed C_N2^{delta_e} rows is used; the other printed rows are in
#: ``TABLE6_DROPPED``.
TABLE6 = {
    "C_N1": {
        "Ma": -0.0003,
        "alpha": -0.4515,
        "delta_e": -0.1517,
        "eta1": 0.0042,
        "eta2": 0.001,
        "eta3": 0.0087,
        "1": -0.0027,
    },
    "C_N2": {
        "Ma": -0.0006,
        "alpha": -0.1236,
        "delta_e": -0.0869,
        "eta1": 0.0009,
        "eta2": -0.0012,
        "eta3": 0.0021,
        "1": 0.0015,
    },
    "C_N3": {
        "Ma": 0.0005,
        "alpha": -0.1365,
        "delta_e": -0.0527,
        "eta1": 0.0009,
        "eta2": 0.0003,
        "eta3": 0.002,
        "1": -0.0044,
    },
}

#: Table 6 rows printed but not used: a stray C_N2^{delta_c} (eq. 30 has no delta_c) and the
#: second of the two C_N2^{delta_e} rows.
TABLE6_DROPPED = {"C_N2^{delta_c}": -0.0926, "C_N2^{delta_e} (second)": -0.0864}

#: Tables 2-6 together, keyed by force coefficient (insertion order: L, D, T, M, N1, N2, N3).
TABLES_2_6 = {
    "C_L": TABLE2,
    "C_D": TABLE3,
    "C_T": TABLE4,
    "C_M": TABLE5,
    **TABLE6,
}


# ------------------------------------------------------------------------------------- §3.3
#: §3.3, after Table 6: "the fitting errors are 0.0672, 0.009, 0.232, 0.0057, 0.0066, 0.0029,
#: and 0.0021, respectively", in the order of eq. 30: L, D, T, M, N1, N2, N3.
FITTING_ERRORS = {
    "C_L": 0.0672,
    "C_D": 0.009,
    "C_T": 0.232,
    "C_M": 0.0057,
    "C_N1": 0.0066,
    "C_N2": 0.0029,
    "C_N3": 0.0021,
}

#: §3.3: "the coefficient of determination is above 0.9 in the fitting".
R2_ABOVE = 0.9


# ------------------------------------------------------------------------------------- Table 7
#: Table 7: trim at Mach 8, 85,000 ft height (units as printed: deg for the angles, eta in
#: ft*slug^0.5, printed "ft*slug"). Keys: "mach" and "h" [ft] the flight condition, then the
#: rows alpha, delta_e, phi and eta = (eta1, eta2, eta3).
TABLE7 = {
    "mach": 8.0,
    "h": 85000.0,
    "alpha_deg": 0.5758,
    "delta_e_deg": 7.9968,
    "phi": 0.51914,
    "eta": (-0.15266, -0.013716, -0.0019934),
}


# ------------------------------------------------------------------- Parker et al. (2007), not the paper
#: Parker et al. (JGCD 30(3), 2007) published values for their rigid COM [parker] (docs/contract.md
#: §9-10), at the precision they are published with: trim at h = 85,000 ft, V = 7702.0808 ft/s;
#: the short-period poles (+1.69, -1.76 rad/s) and the right-half-plane zero of delta_e -> gamma
#: (about +3.5 rad/s).
PARKER = {
    "h": 85000.0,
    "V": 7702.0808,
    "alpha_deg": 1.6443,
    "delta_e_deg": 12.539,
    "phi": 0.26807,
    "sp_poles": (1.69, -1.76),
    "gamma_zero": 3.5,
}
