//! What the simulator (`plunge`) and the tools (`plunge-tools`) share, below both: neither
//! depends on the other, and both read and write recordings through this crate.
//!
//! - [`mcap_file`]: an MCAP recording opened with its integrity checks (CRCs, indexes, damage
//!   found and located), messages by topic and time in log-time order;
//! - [`recording`]: a recording opened for analysis: metadata records, messages of topics;
//! - [`descent`]: the first descent of an impact and its stop rule, one definition for the
//!   simulator's stop rule and the tools' analysis of a recording;
//! - [`output`]: output files that appear whole or not at all, never onto an input;
//! - [`console`]: printing that never panics (a closed pipe is not an error);
//! - [`command_line`]: the four programs' conventions (usage errors, error text, ranges);
//! - [`number`]: numbers in messages, exact and readable;
//! - [`topic_filter`]: which topics a tool keeps (`-y`/`-n`, the same in every tool).

pub mod command_line;
pub mod console;
pub mod descent;
pub mod mcap_file;
pub mod number;
pub mod output;
pub mod recording;
pub mod topic_filter;
