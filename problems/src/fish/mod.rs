//! The knifefish prey strike (Postlethwaite et al. 2009), stated as in `shared/spec/fish-strike.md`.
pub mod body;
