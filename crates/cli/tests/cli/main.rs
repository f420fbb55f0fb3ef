//! The `timestep` command line: one test binary, modules by command.
mod util;

mod adaptive;
mod advise;
mod advise_repeatable;
mod advise_tie;
mod charts;
mod convergence;
mod determinism;
mod determinism_timed;
mod errors;
mod export;
mod issue_022_command_line;
mod issue_027_tethers_and_order;
mod issue_028_bounds_outputs_conventions;
mod issue_030_promises;
mod methods;
mod position_based;
mod render;
mod report;
mod report_numbers;
mod run;
mod stability;
mod work_bounds;
mod work_precision;
