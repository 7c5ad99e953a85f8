//! From settings to checked library objects: the model, its graph, time grid and
//! initial state; the filter; the experiment (truth + filter). Each comes with the
//! record of every setting actually used (the `config` object of a result).
//! `input` reads what the caller names, `model` and `filter` check those parts,
//! `search` the settings of rankings and searches.

mod filter;
mod input;
mod model;
mod search;

pub use filter::*;
pub use input::*;
pub use model::*;
pub use search::*;
