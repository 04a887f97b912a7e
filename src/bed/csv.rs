//! Bed files as CSV: one disc a line, `x_m,y_m,radius_m,vx_m_per_s,vy_m_per_s,omega_rad_per_s`.
//! Numbers are written in Rust's shortest round-trip form, so writing and reading is lossless.
//! This is also the interop path: a bed from another code loads if it follows this layout.

use std::io::{BufRead, Write};

use glam::DVec2;

use crate::physics::DiscSpec;

/// The header line of a bed CSV.
pub const HEADER: &str = "x_m,y_m,radius_m,vx_m_per_s,vy_m_per_s,omega_rad_per_s";

/// A bed file that could not be read.
#[derive(Debug, thiserror::Error)]
pub enum BedCsvError {
    /// I/O failure.
    #[error("bed file: {0}")]
    Io(#[from] std::io::Error),
    /// A line is malformed.
    #[error("bed file line {line}, column {column} ({name}): {reason}")]
    Field {
        /// 1-based line number.
        line: usize,
        /// 1-based column number.
        column: usize,
        /// Column name.
        name: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The file has no discs.
    #[error("bed file has no discs")]
    Empty,
}

/// Writes discs as a bed CSV.
pub fn write(mut out: impl Write, discs: &[DiscSpec]) -> std::io::Result<()> {
    writeln!(out, "{HEADER}")?;
    for d in discs {
        writeln!(
            out,
            "{},{},{},{},{},{}",
            d.position_m.x, d.position_m.y, d.radius_m, d.velocity_m_per_s.x, d.velocity_m_per_s.y, d.omega_rad_per_s
        )?;
    }
    Ok(())
}

/// Reads a bed CSV; masses are `density_kg_per_m3 · π r² · thickness_m`. Blank lines and
/// lines starting with `#` are skipped; the first other line is skipped if it is [`HEADER`];
/// fields may be quoted (RFC 4180) and padded with spaces.
pub fn read(input: impl BufRead, density_kg_per_m3: f64, thickness_m: f64) -> Result<Vec<DiscSpec>, BedCsvError> {
    read_numbered(input, density_kg_per_m3, thickness_m).map(|(discs, _)| discs)
}

/// The 1-based line of byte offsets that come in increasing order, counted once through the
/// file (a bed of 100,000 discs is read in one pass, not one pass a disc).
struct LineCounter<'a> {
    bytes: &'a [u8],
    /// Bytes before this offset are counted in `newlines`.
    counted_to: usize,
    newlines: usize,
}

impl LineCounter<'_> {
    /// The line of the record at `byte`, the line ends at that offset stepped over first.
    fn line_at(&mut self, byte: u64) -> usize {
        let start = (byte as usize).min(self.bytes.len());
        let first = start + self.bytes[start..].iter().take_while(|&&b| b == b'\n' || b == b'\r').count();
        if first >= self.counted_to {
            self.newlines += self.bytes[self.counted_to..first].iter().filter(|&&b| b == b'\n').count();
            self.counted_to = first;
            1 + self.newlines
        } else {
            // An offset before the last one asked for: counted from the start.
            1 + self.bytes[..first].iter().filter(|&&b| b == b'\n').count()
        }
    }
}

/// Reads a bed CSV as [`read`] does, with the 1-based line number of each disc (for messages
/// that point into the file).
pub fn read_numbered(
    input: impl BufRead,
    density_kg_per_m3: f64,
    thickness_m: f64,
) -> Result<(Vec<DiscSpec>, Vec<usize>), BedCsvError> {
    let names: Vec<&'static str> = HEADER.split(',').collect();
    let mut discs = Vec::new();
    let mut lines = Vec::new();
    // The csv crate skips empty lines; `#` and blank lines are skipped below, not by its
    // comment option (which leaves comments out of its positions). A record's line is counted
    // here: the crate's own count is one short after CRLF line ends, and its position may point
    // at the line ends before the record, which are stepped over first.
    let mut bytes = Vec::new();
    let mut input = input;
    input.read_to_end(&mut bytes)?;
    let mut lines_of = LineCounter { bytes: &bytes, counted_to: 0, newlines: 0 };
    let mut reader = csv::ReaderBuilder::new().has_headers(false).trim(csv::Trim::All).flexible(true).from_reader(bytes.as_slice());
    let mut first_data_line = true;
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| lines_of.line_at(p.byte()));
            match e.into_kind() {
                csv::ErrorKind::Io(e) => BedCsvError::Io(e),
                csv::ErrorKind::Utf8 { err, .. } => BedCsvError::Field {
                    line,
                    column: err.field() + 1,
                    name: names.get(err.field()).copied().unwrap_or("(extra field)"),
                    reason: "not UTF-8 text".into(),
                },
                other => BedCsvError::Field { line, column: 1, name: names[0], reason: format!("{other:?}") },
            }
        })?;
        let line_no = record.position().map_or(0, |p| lines_of.line_at(p.byte()));
        let mut fields: Vec<&str> = record.iter().collect();
        // A byte-order mark before the first field of the file (spreadsheets write one) is no
        // part of it.
        if line_no == 1 {
            if let Some(first) = fields.first_mut() {
                *first = first.strip_prefix('\u{feff}').unwrap_or(first);
            }
        }
        if fields.first().is_some_and(|f| f.starts_with('#')) || fields.iter().all(|f| f.is_empty()) {
            continue;
        }
        if std::mem::take(&mut first_data_line) && fields.join(",") == HEADER {
            continue;
        }
        if fields.len() != names.len() {
            return Err(BedCsvError::Field {
                line: line_no,
                column: fields.len().min(names.len()) + 1,
                name: names.get(fields.len()).copied().unwrap_or("(extra field)"),
                reason: format!("expected {} comma-separated numbers, found {}", names.len(), fields.len()),
            });
        }
        let mut v = [0.0; 6];
        for (c, (text, slot)) in fields.iter().zip(v.iter_mut()).enumerate() {
            let value: f64 = text.parse().map_err(|_| BedCsvError::Field {
                line: line_no,
                column: c + 1,
                name: names[c],
                reason: format!("{text:?} is not a number"),
            })?;
            if !value.is_finite() || (c == 2 && value <= 0.0) {
                return Err(BedCsvError::Field {
                    line: line_no,
                    column: c + 1,
                    name: names[c],
                    reason: format!("{value} is not a finite{} number", if c == 2 { " positive" } else { "" }),
                });
            }
            *slot = value;
        }
        let radius_m = v[2];
        lines.push(line_no);
        discs.push(DiscSpec {
            position_m: DVec2::new(v[0], v[1]),
            velocity_m_per_s: DVec2::new(v[3], v[4]),
            angle_rad: 0.0,
            omega_rad_per_s: v[5],
            radius_m,
            mass_kg: density_kg_per_m3 * std::f64::consts::PI * radius_m * radius_m * thickness_m,
        });
    }
    if discs.is_empty() {
        return Err(BedCsvError::Empty);
    }
    Ok((discs, lines))
}
