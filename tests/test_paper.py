"""The paper's numbers live once, in jaxhsv.paper, and every module that quotes them uses that copy."""

import importlib
import math

import jaxhsv
from jaxhsv import paper


def test_values_as_printed():
    # An independent transcription of the paper's text (eq. 27, section 3.1, section 3.3, Table 7).
    assert paper.OMEGA == (19.7437, 47.7851, 94.8203)
    assert paper.DELTA_TAU_DEG == (-2.3835, 0.7047)
    assert list(paper.FITTING_ERRORS.values()) == [0.0672, 0.009, 0.232, 0.0057, 0.0066,
                                                    0.0029, 0.0021]
    assert paper.TABLE7 == {"mach": 8.0, "h": 85000.0, "alpha_deg": 0.5758,
                             "delta_e_deg": 7.9968, "phi": 0.51914,
                             "eta": (-0.15266, -0.013716, -0.0019934)}
    assert paper.TABLE1["alpha"] == (-5 * math.pi / 180, 5 * math.pi / 180)
    assert paper.TABLE1["eta_dot3"] == (-0.03, 0.04)
    # Tables 2-6: number of rows per force as printed (Table 6 less its two dropped rows).
    assert [len(paper.TABLES_2_6[f]) for f in paper.FITTING_ERRORS] == [7, 11, 11, 7, 7, 7, 7]
    assert paper.TABLE6_DROPPED["C_N2^{delta_c}"] == -0.0926
    assert paper.TABLE4["Ma*phi"] == -126.8976 and paper.TABLE5["1"] == -0.887385


def test_consumers_use_the_one_copy():
    beam = importlib.import_module("jaxhsv.structure._beam")
    com = importlib.import_module("jaxhsv.models.com")
    compare = importlib.import_module("jaxhsv.fitting.compare")
    reproduce = importlib.import_module("jaxhsv.report.reproduce")
    aero = importlib.import_module("jaxhsv.plotting.aero")
    fits = importlib.import_module("jaxhsv.plotting.fits")
    t7 = paper.TABLE7

    assert beam.OMEGA_PAPER == com.PAPER_OMEGA == reproduce.PAPER_OMEGA == paper.OMEGA
    assert beam.DELTA_TAU_PAPER_DEG == reproduce.PAPER_DELTA_TAU_DEG == paper.DELTA_TAU_DEG
    assert beam.ETA_TABLE7 == aero.ETA_T7 == t7["eta"]
    assert compare.TABLE7 == reproduce.TABLE7 == t7
    assert com.PAPER_FITTING_ERRORS == reproduce.PAPER_FIT_ERRORS == paper.FITTING_ERRORS
    assert com.paper_coefficients().as_dict() == paper.TABLES_2_6
    assert (aero.MACH, aero.ALT_FT, aero.DELTA_E_DEG, aero.PHI) == (
        t7["mach"], t7["h"], t7["delta_e_deg"], t7["phi"])
    assert fits.TABLE7_AT["delta_e"] == t7["delta_e_deg"] * math.pi / 180
    assert [fits.TABLE7_AT[f"eta{i}"] for i in (1, 2, 3)] == list(t7["eta"])
    assert reproduce.PARKER == paper.PARKER


def test_public_module():
    """``jaxhsv.paper`` is public: imported by the package, ``__all__`` names every constant it
    holds (and nothing else), and the docs table of docs/contract.md lists each of them."""
    import pathlib

    assert jaxhsv.paper is paper
    consts = sorted(k for k in vars(paper) if k.isupper())
    assert sorted(paper.__all__) == consts
    contract = (pathlib.Path(__file__).resolve().parents[1] / "docs" / "contract.md").read_text()
    section = contract.split("## 13. The paper's reference numbers")[1].split("\n## ")[0]
    for name in consts:
        assert f"`{name}`" in section, name
