"""The package's own exceptions: every refusal of the reader is one of these."""


class PlungeMcapError(Exception):
    """Base class of the package's errors."""


class NoFrameAt(PlungeMcapError, LookupError):
    """No /particles/state frame answers the time asked for: before the first frame, beyond the
    recording's last, or farther than the recording's frame interval after the frame before it
    (a sweep run's frames are its start and end). The message names the frames on either side;
    `frame_at(t, nearest=True)` takes the nearest instead, as `plunge-replay --at-s --nearest`."""


class DamagedFile(PlungeMcapError, ValueError):
    """The file cannot be trusted: it contradicts itself (plunge_mcap.consistency) or is not a
    finished recording. The message names the file and the record."""
