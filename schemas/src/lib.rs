//! Message schemas, topic names and recording helpers shared by plunge and its tools (filled by the recording issue).
