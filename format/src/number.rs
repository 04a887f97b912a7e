//! Numbers in messages: exact (round-trip) and readable, `0.00188` rather than `1.88e-3`,
//! `5.2e-8` rather than `0.000000052`, never `1e0`.

/// `x` in its shortest round-trip form: positional when 10⁻³ ≤ |x| < 10⁶ (or 0), otherwise
/// with an exponent.
pub fn number(x: f64) -> String {
    if positional(x) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// [`number`] of an f32 value: its shortest f32 round-trip form.
pub fn number_f32(x: f32) -> String {
    if positional(f64::from(x)) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn positional(x: f64) -> bool {
    x == 0.0 || (1e-3..1e6).contains(&x.abs()) || !x.is_finite()
}

#[cfg(test)]
mod tests {
    use super::{number, number_f32};

    #[test]
    fn positional_in_the_middle_exponent_at_the_ends() {
        assert_eq!(number(1.0), "1");
        assert_eq!(number(0.00188), "0.00188");
        assert_eq!(number(-9.81), "-9.81");
        assert_eq!(number(5.219826157759213e-8), "5.219826157759213e-8");
        assert_eq!(number(2.5e7), "2.5e7");
        assert_eq!(number(0.0), "0");
        assert_eq!(number_f32(0.0025), "0.0025");
        assert_eq!(number_f32(0.0005), "5e-4");
        assert_eq!(number_f32(2.0080619e-10), "2.0080619e-10");
    }
}
