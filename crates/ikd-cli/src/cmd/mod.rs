//! One module per subcommand, plus the arguments they share.
pub mod args;
pub mod bench;
pub mod call;
pub mod chains;
pub mod demo;
pub mod describe;
pub mod fk;
pub mod ik;
pub mod instances;
pub mod ping;
pub mod robots;
pub mod serve;
pub mod sim;
pub mod solve;
