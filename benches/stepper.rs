//! Criterion benchmark of the impact stepper (filled below).
fn main() {}
