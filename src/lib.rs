//! granchain: a simulator of 1D granular chains and the stages that reproduce
//! Rosas & Lindenberg, "Pulse dynamics in a chain of granules with friction".
//! See ARCHITECTURE.md for the code map and its invariants.

pub mod ledger;
pub mod report;
pub mod sim;
