//! dmoc
