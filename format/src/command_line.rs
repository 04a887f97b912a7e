//! What the tools' binaries share about their command lines: parsing, exit statuses, errors.

use std::process::ExitCode;

/// Exit status of a command line that clap refuses (every plunge tool, as clap's default).
pub const USAGE_ERROR: u8 = 2;

/// Parses the command line into `A`. `--help` and `--version` print to stdout and the
/// program succeeds; a usage error is printed to stderr and exits with [`USAGE_ERROR`].
pub fn parse_args<A: clap::Parser>() -> Result<A, ExitCode> {
    A::try_parse().map_err(|e| {
        let _ = e.print();
        if e.use_stderr() {
            ExitCode::from(USAGE_ERROR)
        } else {
            ExitCode::SUCCESS
        }
    })
}

/// An error and its causes on one line, each cause left out when the text before it already
/// says it (an I/O error named by its file and quoted as its own cause appears once).
pub fn error_text(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let cause = cause.to_string();
        if !text.contains(&cause) {
            text = format!("{text}: {cause}");
        }
    }
    text
}

/// A flag's value that must be a finite number > 0 (a value starting with `-` is refused by
/// this rule when the flag allows hyphen values, not read as flags).
pub fn positive_number(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(_) => Err(format!("must be a finite number > 0 (got {text})")),
        Err(e) => Err(format!("{text:?} is not a number: {e}")),
    }
}

/// A range `MIN,MAX` of two numbers (a flag's value), MIN ≤ MAX.
pub fn number_range(text: &str) -> Result<(f64, f64), String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [low, high] = parts[..] else {
        return Err(format!("expected MIN,MAX (two numbers), got {text:?}"));
    };
    let number = |s: &str| s.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| format!("{s:?} is not a finite number"));
    let (low, high) = (number(low)?, number(high)?);
    if low > high {
        return Err(format!("MIN {low} is above MAX {high}"));
    }
    Ok((low, high))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_range_is_two_ordered_finite_numbers() {
        assert_eq!(number_range("0,5"), Ok((0.0, 5.0)));
        assert_eq!(number_range(" 1e-3 , 2 "), Ok((1e-3, 2.0)));
        for bad in ["5", "0,5,6", "a,5", "5,0", "0,inf", ""] {
            assert!(number_range(bad).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn a_cause_quoted_by_its_error_is_not_repeated() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "No such file or directory (os error 2)");
        let e = anyhow::Error::new(io).context("missing.mcap: No such file or directory (os error 2)");
        assert_eq!(error_text(&e), "missing.mcap: No such file or directory (os error 2)");
        let e = anyhow::anyhow!("bad magic").context("reading in.mcap");
        assert_eq!(error_text(&e), "reading in.mcap: bad magic");
    }
}
