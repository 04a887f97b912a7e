//! Which messages to replay: topic regexes and a log-time range.

use regex::Regex;

use super::error::{ReplayError, Result};

/// Selects messages by topic and log time, with the semantics of `mcap filter`:
/// a topic is kept if it matches any include regex (or there is none) and no exclude
/// regex; regexes search anywhere in the topic (anchor them with `^…$` for an exact
/// match); the time range is `[start_ns, end_ns)` in log time.
#[derive(Clone, Debug, Default)]
pub struct MessageFilter {
    include: Vec<Regex>,
    exclude: Vec<Regex>,
    /// First log time kept (ns, inclusive).
    pub start_ns: u64,
    /// Log time at which the range ends (ns, exclusive); `None` = to the end.
    pub end_ns: Option<u64>,
}

fn compile(patterns: &[String]) -> Result<Vec<Regex>> {
    patterns
        .iter()
        .map(|p| Regex::new(p).map_err(|source| ReplayError::Regex { pattern: p.clone(), source }))
        .collect()
}

/// Converts seconds to nanoseconds of log time, rejecting negative or non-finite values.
pub fn seconds_to_ns(seconds: f64, flag: &str) -> Result<u64> {
    if !seconds.is_finite() || seconds < 0.0 {
        return Err(ReplayError::Invalid(format!("{flag} must be a finite time ≥ 0 s, got {seconds}")));
    }
    Ok((seconds * 1e9).round() as u64)
}

impl MessageFilter {
    /// Everything.
    pub fn all() -> Self {
        Self::default()
    }

    /// The messages of exactly these topics, at any time.
    pub fn exact_topics(topics: &[&str]) -> Self {
        let exact: Vec<String> = topics.iter().map(|t| format!("^{}$", regex::escape(t))).collect();
        Self::new(&exact, &[], 0, None).expect("escaped topics are valid regexes")
    }

    /// A filter from include and exclude regexes (possibly empty) and a log-time range.
    pub fn new(include: &[String], exclude: &[String], start_ns: u64, end_ns: Option<u64>) -> Result<Self> {
        if let Some(end) = end_ns {
            if end < start_ns {
                return Err(ReplayError::Invalid(format!("end ({end} ns) is before start ({start_ns} ns)")));
            }
        }
        Ok(Self { include: compile(include)?, exclude: compile(exclude)?, start_ns, end_ns })
    }

    /// Only `topic`, exactly, at any time.
    pub fn topic(topic: &str) -> Result<Self> {
        Self::new(&[format!("^{}$", regex::escape(topic))], &[], 0, None)
    }

    /// Whether messages on `topic` are kept.
    pub fn keeps_topic(&self, topic: &str) -> bool {
        (self.include.is_empty() || self.include.iter().any(|r| r.is_match(topic)))
            && !self.exclude.iter().any(|r| r.is_match(topic))
    }

    /// Whether a message logged at `log_time_ns` is in the range.
    pub fn keeps_time(&self, log_time_ns: u64) -> bool {
        log_time_ns >= self.start_ns && self.end_ns.is_none_or(|end| log_time_ns < end)
    }

    /// Whether any message logged in `[first_ns, last_ns]` (both inclusive, as in a chunk
    /// index) can be in the range.
    pub fn overlaps(&self, first_ns: u64, last_ns: u64) -> bool {
        last_ns >= self.start_ns && self.end_ns.is_none_or(|end| first_ns < end)
    }
}
