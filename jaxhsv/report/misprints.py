"""The paper's misprints and inconsistencies (docs/contract.md, "The paper's misprints") and what
jaxhsv does instead."""

MISPRINTS = [
    (
        "eq. 18",
        "T* = T[1 + M² + 0.58(T_w/T − 1)]",
        "Eckert's reference temperature T* = T_e[1 + 0.032 M_e² + 0.58(T_w/T_e − 1)] "
        "(docs/contract.md §6.3).",
    ),
    (
        "eq. 19",
        "τ_w = (½ ρ∞ V∞²) C_f",
        "Reference-temperature method: τ_w = C_f* · ½ ρ* V_e² with the surface edge state.",
    ),
    (
        "eq. 22",
        "inconsistent signs in L_vis, D_vis (D_vis = N sin α − A cos α)",
        "Friction added as body-axis force vectors before eq. 23 converts to lift/drag "
        "(docs/contract.md §6.3).",
    ),
    (
        "eqs. 14-16",
        "garbled unsteady integrands (tan τ² terms, mismatched brackets)",
        "Re-derived from linear piston theory, eqs. 12-13; derivation in docs/model.md.",
    ),
    (
        "eq. 24",
        "limits ∫ from L_f to L_n for the nacelle; p_da/p_en labels swapped",
        "Nacelle integrated over [L_f, L_f + L_n]; aftbody over [L_f + L_n, L].",
    ),
    (
        "eq. 26",
        "q̇ = I_yy/M, θ̇ = a, θ called 'pitch acceleration'",
        "Q̇ = M/I_yy, θ̇ = Q, θ is the pitch angle (docs/contract.md §8).",
    ),
    ("eq. 27", "second 'ω2 = 94.8203'", "Read as ω3 = 94.8203 rad/s."),
    (
        "section 2.1",
        "'uniform free-free beam'",
        "A uniform beam gives frequency ratios 2.76, 5.40, not the paper's 2.42, 4.80: the beam "
        "was non-uniform; jaxhsv calibrates a non-uniform beam to eq. 27 "
        "(docs/contract.md §5, §11).",
    ),
    (
        "Table 7 / eq. 2",
        "η in 'ft·slug'",
        "With mass-normalised modes η is not in ft·slug: per unit span (mass per length and "
        "span, slug/ft²) η is in (slug·ft)^½, so that φ η is in ft; docs/contract.md §1 writes "
        "ft·slug^½, the unit for a beam of unit span (docs/structure.md).",
    ),
    (
        "eq. 30",
        "C_M line prints 'C_M^{η1}' without η1",
        "Read as C_M^{η1} · η1.",
    ),
    (
        "Table 6",
        "stray C_N2^{δc} row and a duplicated C_N2^{δe}",
        "The first C_N2^{δe} value is used and the δc row ignored (see "
        "jaxhsv.models.com.paper_coefficients docstring).",
    ),
    (
        "Table 4",
        "thrust coefficients inconsistent with the rest (C_T sums to a large negative value at Table 7)",
        "Shipped as printed, flagged as not self-consistent; its trim attempt is reported.",
    ),
    (
        "section 3.3",
        "S, c̄, z_T, m, I_yy not given",
        "Parker et al. (2007) values used for the paper COM [parker].",
    ),
    (
        "geometry (ref. [3] values)",
        "τ2 = 14.342° does not close the outline (14.41° does); A_n · h_i taller than the aftbody",
        "One consistent closure rule and nozzle reading chosen and documented (docs/model.md).",
    ),
]
