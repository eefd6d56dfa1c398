//! The one integration-test binary: physics laws of the simulator, theory
//! against independent values, analysis, and every figure stage end to end on
//! tiny parameters. Slow tests run only with GRANCHAIN_SLOW=1.

mod analysis;
mod bca;
mod cache;
mod cli;
mod cluster;
mod crosscheck;
mod ext;
mod figures;
mod gate;
mod harmonic;
mod hetero;
mod pictures;
mod plot;
mod report;
mod robust;
mod sim;
mod simulate;
mod slurm;
mod spheres;
mod theory;
mod tidy;
