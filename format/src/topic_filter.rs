//! Which topics a tool keeps, with the grammar of `mcap filter`, the same in `plunge-slice`
//! and `plunge-replay`: `-y/--include-topic-regex` keeps the topics matching any of its
//! regexes, `-n/--exclude-topic-regex` drops them; each regex matches the whole topic (the
//! pattern becomes `^(?:…)$`, so `/energy|/log` is anchored as a whole and `/particles`
//! matches neither `/particles/state` nor `/particles/scene`: write `/particles/.*`); the two
//! kinds cannot be combined.

use regex::Regex;

/// Which topics to keep: all, those matching any include regex, or those matching no exclude
/// regex. Regexes match the whole topic.
#[derive(Clone, Debug)]
pub struct TopicFilter(TopicRule);

/// The rule behind a [`TopicFilter`]; its regexes are already anchored.
#[derive(Clone, Debug)]
enum TopicRule {
    All,
    Include(Vec<Regex>),
    Exclude(Vec<Regex>),
}

impl TopicFilter {
    /// Keeps every topic.
    pub fn all() -> Self {
        Self(TopicRule::All)
    }

    /// Keeps the topics matching any of `include`, or, if `exclude` is given instead, those
    /// matching none of `exclude`; neither keeps all. Each pattern must match the whole topic.
    /// Giving both is an error, as in `mcap filter`.
    pub fn new(include: &[String], exclude: &[String]) -> Result<Self, TopicFilterError> {
        let rule = match (include.is_empty(), exclude.is_empty()) {
            (true, true) => TopicRule::All,
            (false, true) => TopicRule::Include(anchored(include)?),
            (true, false) => TopicRule::Exclude(anchored(exclude)?),
            (false, false) => return Err(TopicFilterError::Both),
        };
        Ok(Self(rule))
    }

    /// Whether it keeps every topic.
    pub fn keeps_all(&self) -> bool {
        matches!(self.0, TopicRule::All)
    }

    /// Whether messages on `topic` are kept.
    pub fn matches(&self, topic: &str) -> bool {
        match &self.0 {
            TopicRule::All => true,
            TopicRule::Include(regexes) => regexes.iter().any(|r| r.is_match(topic)),
            TopicRule::Exclude(regexes) => !regexes.iter().any(|r| r.is_match(topic)),
        }
    }
}

/// Compiles `patterns` so that each matches whole topics only.
fn anchored(patterns: &[String]) -> Result<Vec<Regex>, TopicFilterError> {
    patterns
        .iter()
        .map(|pattern| {
            Regex::new(&format!("^(?:{pattern})$"))
                .map_err(|source| TopicFilterError::Regex { pattern: pattern.clone(), source })
        })
        .collect()
}

/// A topic filter that cannot be built.
#[derive(Debug, thiserror::Error)]
pub enum TopicFilterError {
    /// A topic regex does not compile.
    #[error("invalid topic regex `{pattern}`")]
    Regex {
        /// The pattern as given.
        pattern: String,
        /// The regex crate's complaint.
        source: regex::Error,
    },
    /// Include and exclude regexes were both given.
    #[error("can only use one of --include-topic-regex (-y) and --exclude-topic-regex (-n)")]
    Both,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn filter(include: &[&str], exclude: &[&str]) -> TopicFilter {
        let owned = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        TopicFilter::new(&owned(include), &owned(exclude)).expect("valid filter")
    }

    #[test]
    fn regexes_match_whole_topics() {
        let energy_or_log = filter(&["/energy|/log"], &[]);
        assert!(energy_or_log.matches("/energy") && energy_or_log.matches("/log"));
        assert!(!energy_or_log.matches("/energy/extra") && !energy_or_log.matches("/logs"));
        let particles = filter(&["/particles"], &[]);
        assert!(!particles.matches("/particles/state"), "a prefix is not the topic");
        assert!(filter(&["/particles/.*"], &[]).matches("/particles/scene"));
        let no_contacts = filter(&[], &["/contacts"]);
        assert!(!no_contacts.matches("/contacts") && no_contacts.matches("/contacts/forces"));
        assert!(filter(&[], &[]).matches("/anything"));
        assert!(matches!(TopicFilter::new(&["a".into()], &["b".into()]), Err(TopicFilterError::Both)));
        assert!(matches!(TopicFilter::new(&["(".into()], &[]), Err(TopicFilterError::Regex { .. })));
    }
}
