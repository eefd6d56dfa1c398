//! The theory ledger: every constant the paper prints that this module can compute, with
//! the paper's value beside the computed one. Turning these into ledger claims (verdicts,
//! JSON, provenance) is left to the integrator's ledger module.

use super::cylinder::CylinderConstants;
use super::nesterenko::{sph_vb_prefactor, NesterenkoConstants};
use serde::Serialize;

/// One printed constant of the paper and its computed value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TheoryValue {
    /// Stable ledger id, e.g. "theory.cyl_N".
    pub id: &'static str,
    /// The value the paper prints (or, for derived ids, evaluates from printed values).
    pub paper: f64,
    /// The value computed here.
    pub value: f64,
    /// Decimals the paper prints.
    pub printed_digits: u32,
    /// One sentence: what was computed.
    pub definition: &'static str,
    /// The paper's equation label.
    pub equation: &'static str,
}

/// Total energy of the unit impulse, used for every E-dependent printed value.
const E_HALF: f64 = 0.5;

/// The paper's A0 for spheres (`eq:numbers`), used for its implied v_b prefactor.
const PAPER_A0: f64 = 0.765;

/// All theory constants the paper prints, computed for E = 1/2 (`eq:normalization`,
/// `eq:ntilde`, the energy split after `eq:vsubb`, `eq:numbers`, `eq:vbhertz`).
pub fn ledger_entries() -> Vec<TheoryValue> {
    // Fixed, valid arguments: a failure here is a bug in this module, not a user error.
    let cyl = CylinderConstants::new(E_HALF).expect("cylinder constants at E = 1/2");
    let sph = NesterenkoConstants::new(2.5, E_HALF).expect("sphere constants at E = 1/2");
    let vb_value = sph_vb_prefactor(sph.a0).expect("finite A0");
    let vb_paper = sph_vb_prefactor(PAPER_A0).expect("finite A0");
    vec![
        TheoryValue {
            id: "theory.cyl_N_over_sqrtEp",
            paper: 3.533,
            value: cyl.n_over_sqrt_ep,
            printed_digits: 3,
            definition: "N/sqrt(E_p) = (int_{xi_0}^inf Ai^4(2^{1/3} y) dy)^{-1/2}, tanh-sinh quadrature",
            equation: "eq:normalization",
        },
        TheoryValue {
            id: "theory.cyl_Ntilde_over_sqrtEp",
            paper: 1.379,
            value: cyl.ntilde_over_sqrt_ep,
            printed_digits: 3,
            definition: "N~/sqrt(E_p) = int_{xi_0}^inf Ai^2(2^{1/3} y) dy / (int_{xi_0}^inf Ai^4)^{1/2}",
            equation: "eq:ntilde",
        },
        TheoryValue {
            id: "theory.cyl_N",
            paper: 2.431,
            value: cyl.n_norm,
            printed_digits: 3,
            definition: "N at total energy E = 1/2 with E_p = E/(1 + E_b/E_p)",
            equation: "eq:normalization",
        },
        TheoryValue {
            id: "theory.cyl_Ntilde",
            paper: 0.949,
            value: cyl.n_tilde,
            printed_digits: 3,
            definition: "N~ at total energy E = 1/2 with E_p = E/(1 + E_b/E_p)",
            equation: "eq:ntilde",
        },
        TheoryValue {
            id: "theory.cyl_c",
            paper: 0.158,
            value: cyl.c,
            printed_digits: 3,
            definition: "c = N~/6 at E = 1/2, prefactor of v_b = -c k^{-5/6}",
            equation: "eq:vsubb",
        },
        TheoryValue {
            id: "theory.cyl_pulse_energy_fraction",
            paper: 0.947,
            value: cyl.pulse_energy_fraction,
            printed_digits: 3,
            definition: "E_p/E = 1/(1 + E_b/E_p), E_b/E_p = (1/2)(N~/6)^2 zeta(5/3)/E_p",
            equation: "eq:vsubb",
        },
        TheoryValue {
            id: "theory.sph_A0",
            paper: 0.765,
            value: sph.a0,
            printed_digits: 3,
            definition: "A0 for n = 5/2 from c0^2 A0^2 I(8)/(2 alpha) = K = E n/(n+2), E = 1/2",
            equation: "eq:numbers",
        },
        TheoryValue {
            id: "theory.sph_c0",
            paper: 0.836,
            value: sph.c0,
            printed_digits: 3,
            definition: "c0 = sqrt(2/n) A0^{(n-2)/2} for n = 5/2, E = 1/2",
            equation: "eq:numbers",
        },
        TheoryValue {
            id: "theory.sph_vb_prefactor",
            paper: vb_paper,
            value: vb_value,
            printed_digits: 3,
            definition: "sqrt(5/2) pi A0/6, coefficient of gamma in v_b; paper value from its printed A0 = 0.765",
            equation: "eq:vbhertz",
        },
    ]
}
