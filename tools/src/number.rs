//! Numbers in messages: exact (round-trip) and readable, `0.00188` rather than `1.88e-3`,
//! `5.2e-8` rather than `0.000000052`, never `1e0`.

/// `x` in its shortest round-trip form: positional when 10⁻³ ≤ |x| < 10⁶ (or 0), otherwise
/// with an exponent.
pub fn number(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn positional_in_the_middle_exponent_at_the_ends() {
        assert_eq!(number(1.0), "1");
        assert_eq!(number(0.00188), "0.00188");
        assert_eq!(number(-9.81), "-9.81");
        assert_eq!(number(5.219826157759213e-8), "5.219826157759213e-8");
        assert_eq!(number(2.5e7), "2.5e7");
        assert_eq!(number(0.0), "0");
    }
}
