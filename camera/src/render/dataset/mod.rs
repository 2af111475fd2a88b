//! The labelled dataset: the randomised docking scene and its writers.
