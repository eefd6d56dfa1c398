//! Analysis: `Trace -> numbers and tables`, pure. Fits, energy-budget
//! quantities, scaled profiles and ejection velocities. Plotting, files and
//! the paper's closed forms are left to others.

pub mod ejection;
pub mod energy;
pub mod field;
pub mod fit;
pub mod profile;
pub mod pulse;
pub mod sphere;
