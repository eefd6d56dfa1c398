//! granchain: a simulator of 1D granular chains and the stages that reproduce
//! Rosas & Lindenberg, "Pulse dynamics in a chain of granules with friction".
//! See ARCHITECTURE.md for the code map and its invariants.

pub mod analysis;
pub mod cluster;
pub mod cost;
pub mod crosscheck;
pub mod figures;
pub mod gate;
pub mod ledger;
pub mod pipeline;
pub mod plot;
pub mod report;
pub mod sim;
pub mod store;
pub mod system;
pub mod table;
pub mod theory;
