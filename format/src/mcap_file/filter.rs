//! Which messages to replay: topic regexes and a log-time range.

use super::error::{ReplayError, Result};
use crate::topic_filter::TopicFilter;

/// Selects messages by topic and log time, with the semantics of `mcap filter` (and of
/// `plunge-slice`): a [`TopicFilter`] (include or exclude regexes, each matching the whole
/// topic) and the log-time range `[start_ns, end_ns)`.
#[derive(Clone, Debug)]
pub struct MessageFilter {
    topics: TopicFilter,
    /// First log time kept (ns, inclusive).
    pub start_ns: u64,
    /// Log time at which the range ends (ns, exclusive); `None` = to the end.
    pub end_ns: Option<u64>,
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
        Self { topics: TopicFilter::all(), start_ns: 0, end_ns: None }
    }

    /// The messages of exactly these topics, at any time.
    pub fn exact_topics(topics: &[&str]) -> Self {
        let exact: Vec<String> = topics.iter().map(|t| regex::escape(t)).collect();
        Self::new(&exact, &[], 0, None).expect("escaped topics are valid regexes")
    }

    /// A filter from include or exclude regexes (possibly none; not both) and a log-time
    /// range.
    pub fn new(include: &[String], exclude: &[String], start_ns: u64, end_ns: Option<u64>) -> Result<Self> {
        if let Some(end) = end_ns {
            if end < start_ns {
                return Err(ReplayError::Invalid(format!("end ({end} ns) is before start ({start_ns} ns)")));
            }
        }
        Ok(Self { topics: TopicFilter::new(include, exclude)?, start_ns, end_ns })
    }

    /// Only `topic`, exactly, at any time.
    pub fn topic(topic: &str) -> Self {
        Self::exact_topics(&[topic])
    }

    /// Whether it keeps every message (no topic regex, no time bound).
    pub fn keeps_all(&self) -> bool {
        self.topics.keeps_all() && self.start_ns == 0 && self.end_ns.is_none()
    }

    /// Whether messages on `topic` are kept.
    pub fn keeps_topic(&self, topic: &str) -> bool {
        self.topics.matches(topic)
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
