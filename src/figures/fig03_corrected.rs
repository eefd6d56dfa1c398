//! Fig. 3 of the paper (`fig:newscaling`), cylinders (n = 2): as Fig. 2, with the
//! ordinate divided by the empirical amplitude correction of b(t) = t^{1/6}
//! (1 + 27 gamma^3 t), gamma = 0, 0.001, 0.01, 0.02. The implementation is
//! shared with Fig. 2 (`fig02_scaling::build_profiles`); this file states the
//! figure and its claim, `cyl.amplitude_correction_improves`.

use super::fig02_scaling::{build_profiles, profile_runs};
use super::{FigureError, Mode, RunSet, Stage, StageOutput};
use crate::sim::RunSpec;

pub struct Fig03;

impl Stage for Fig03 {
    fn id(&self) -> &'static str {
        "fig03"
    }
    fn runs(&self, mode: Mode) -> Vec<RunSpec> {
        profile_runs(mode)
    }
    fn build(&self, set: &RunSet, mode: Mode) -> Result<StageOutput, FigureError> {
        build_profiles(self.id(), set, mode, true)
    }
}
