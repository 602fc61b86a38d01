//! The library part of the `quadtrack` command: the analyses its subcommands print, public so that
//! tests can check them directly (`check_gains`: the search domain of the Omega_3 minimum).
#![forbid(unsafe_code)]

pub mod check_gains;
pub mod shipped;
pub mod tuning;
