"""The paper's misprints and inconsistencies (SPEC sections 3-9) and what jaxhsv does instead."""

MISPRINTS = [
    (
        "eq. 18",
        "T* = T[1 + M^2 + 0.58(T_w/T - 1)]",
        "Eckert's reference temperature T* = T_e[1 + 0.032 M_e^2 + 0.58(T_w/T_e - 1)] (SPEC 6.3).",
    ),
    (
        "eq. 19",
        "tau_w = (1/2 rho_inf V_inf^2) C_f",
        "Reference-temperature method: tau_w = C_f* (1/2) rho* V_e^2 with the surface edge state.",
    ),
    (
        "eq. 22",
        "inconsistent signs in L_vis, D_vis (D_vis = N sin a - A cos a)",
        "Friction added as body-axis force vectors before eq. 23 converts to lift/drag (SPEC 6.3).",
    ),
    (
        "eqs. 14-16",
        "garbled unsteady integrands (tan tau^2 terms, mismatched brackets)",
        "Re-derived from linear piston theory, eqs. 12-13; derivation in docs/model.md.",
    ),
    (
        "eq. 24",
        "limits int_{L_f}^{L_n} for the nacelle; p_da/p_en labels swapped",
        "Nacelle integrated over [L_f, L_f + L_n]; aftbody over [L_f + L_n, L].",
    ),
    (
        "eq. 26",
        "q_dot = I_yy/M, theta_dot = a, theta called 'pitch acceleration'",
        "Q_dot = M/I_yy, theta_dot = Q, theta is the pitch angle (SPEC 8).",
    ),
    ("eq. 27", "second 'omega_2 = 94.8203'", "Read as omega_3 = 94.8203 rad/s."),
    (
        "section 2.1",
        "'uniform free-free beam'",
        "A uniform beam gives frequency ratios 2.76, 5.40, not the paper's 2.42, 4.80: the beam "
        "was non-uniform; jaxhsv calibrates a non-uniform beam to eq. 27 (SPEC 5, 11).",
    ),
    (
        "Table 7 / eq. 2",
        "eta in 'ft*slug'",
        "With mass-normalised modes eta has units ft*slug^(1/2) (SPEC 1).",
    ),
    (
        "eq. 30",
        "C_M line prints 'C_M^{eta1}' without eta1",
        "Read as C_M^{eta1} * eta1.",
    ),
    (
        "Table 6",
        "stray C_N2^{delta_c} row and a duplicated C_N2^{delta_e}",
        "The first C_N2^{delta_e} value is used and the delta_c row ignored (see "
        "jaxhsv.models.com.paper_coefficients docstring).",
    ),
    (
        "Table 4",
        "thrust coefficients inconsistent with the rest (C_T sums to a large negative value at Table 7)",
        "Shipped as printed, flagged as not self-consistent; its trim attempt is reported.",
    ),
    (
        "section 3.3",
        "S, c_bar, z_T, m, I_yy not given",
        "Parker et al. (2007) values used for the paper COM [parker].",
    ),
    (
        "geometry (ref. [3] values)",
        "tau_2 = 14.342 deg does not close the outline (14.41 deg does); A_n * h_i taller than the aftbody",
        "One consistent closure rule and nozzle reading chosen and documented (docs/model.md).",
    ),
]
