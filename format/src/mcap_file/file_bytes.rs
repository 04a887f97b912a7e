//! The bytes of an indexed recording: the whole file in memory, or the file on disk read only
//! where its indexes point.
//!
//! A reader of a few topics (`plunge-stats` reads the projectile track, the ledger and two
//! particle frames) then never copies the particle frames into memory: copying a 97 MB
//! recording into a fresh buffer (page faults, then unmapping it) was 58 % of a `plunge-stats`
//! read. The whole file is still read once, through a small buffer, for its data-section CRC
//! ([`FileBytes::crc32_of_prefix`]), so one damaged byte anywhere still refuses it.
//!
//! Ranges are read when asked for: a file changed in place after it was opened can give
//! bytes its CRC check did not see. plunge's writers never change a finished file (they write
//! a new one and rename it), and every chunk read is checked against its own CRC again.

use std::borrow::Cow;
use std::fs::File;
use std::os::unix::fs::FileExt;

use mcap::sans_io::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};
use mcap::Summary;

use super::integrity::Damage;

/// Bytes read per block when a whole section is checksummed from disk.
const CRC_BLOCK_BYTES: usize = 1 << 20;

/// Where an indexed recording's bytes are.
pub enum FileBytes {
    /// The whole file in memory.
    Whole(Vec<u8>),
    /// The file on disk, `len` bytes long when it was opened.
    OnDisk {
        /// The open file.
        file: File,
        /// Its length (bytes).
        len: u64,
    },
}

impl FileBytes {
    /// The file's length (bytes).
    pub fn len(&self) -> u64 {
        match self {
            Self::Whole(bytes) => bytes.len() as u64,
            Self::OnDisk { len, .. } => *len,
        }
    }

    /// The whole file in memory.
    pub fn into_whole(self) -> std::io::Result<Vec<u8>> {
        match self {
            Self::Whole(bytes) => Ok(bytes),
            Self::OnDisk { mut file, len } => {
                let mut bytes = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
                std::io::Read::read_to_end(&mut file, &mut bytes)?;
                Ok(bytes)
            }
        }
    }

    /// `length` bytes from `offset`, or why they cannot be had (outside the file, or a failed read).
    pub fn read(&self, offset: u64, length: u64) -> Result<Cow<'_, [u8]>, Damage> {
        let outside = || format!("bytes {offset}–{} are outside the file ({} bytes)", offset.saturating_add(length), self.len());
        let end = offset.checked_add(length).filter(|end| *end <= self.len()).ok_or_else(outside)?;
        match self {
            Self::Whole(bytes) => Ok(Cow::Borrowed(&bytes[offset as usize..end as usize])),
            Self::OnDisk { file, .. } => {
                let mut out = vec![0; usize::try_from(length).map_err(|_| outside())?];
                file.read_exact_at(&mut out, offset).map_err(|e| format!("reading bytes {offset}–{end}: {e}"))?;
                Ok(Cow::Owned(out))
            }
        }
    }

    /// The last `length` bytes (all of them in a shorter file).
    pub fn tail(&self, length: u64) -> Result<Cow<'_, [u8]>, Damage> {
        let length = length.min(self.len());
        self.read(self.len() - length, length)
    }

    /// The CRC-32 of the first `end` bytes, read from disk block by block.
    pub fn crc32_of_prefix(&self, end: u64) -> Result<u32, Damage> {
        match self {
            Self::Whole(bytes) => {
                let prefix = bytes.get(..end as usize).ok_or_else(|| format!("byte {end} is past the end of the file"))?;
                Ok(crc32fast::hash(prefix))
            }
            Self::OnDisk { file, len } => {
                if end > *len {
                    return Err(format!("byte {end} is past the end of the file ({len} bytes)"));
                }
                let mut hasher = crc32fast::Hasher::new();
                let mut block = vec![0; CRC_BLOCK_BYTES];
                let mut at = 0u64;
                while at < end {
                    let n = (end - at).min(CRC_BLOCK_BYTES as u64) as usize;
                    file.read_exact_at(&mut block[..n], at).map_err(|e| format!("reading bytes {at}–{}: {e}", at + n as u64))?;
                    hasher.update(&block[..n]);
                    at += n as u64;
                }
                Ok(hasher.finalize())
            }
        }
    }

    /// The summary section, parsed by the mcap crate, if the file has one.
    pub fn summary(&self) -> mcap::McapResult<Option<Summary>> {
        match self {
            Self::Whole(bytes) => Summary::read(bytes),
            Self::OnDisk { file, len } => {
                let mut reader = SummaryReader::new_with_options(SummaryReaderOptions::default().with_file_size(*len));
                let mut at = 0u64;
                while let Some(event) = reader.next_event() {
                    match event? {
                        SummaryReadEvent::ReadRequest(n) => {
                            let buffer = reader.insert(n);
                            let got = file.read_at(buffer, at)?;
                            at += got as u64;
                            reader.notify_read(got);
                        }
                        SummaryReadEvent::SeekRequest(to) => {
                            at = match to {
                                std::io::SeekFrom::Start(p) => p,
                                std::io::SeekFrom::End(d) => len.checked_add_signed(d).ok_or(mcap::McapError::BadIndex)?,
                                std::io::SeekFrom::Current(d) => at.checked_add_signed(d).ok_or(mcap::McapError::BadIndex)?,
                            };
                            reader.notify_seeked(at);
                        }
                    }
                }
                Ok(reader.finish())
            }
        }
    }
}
