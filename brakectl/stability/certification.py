"""The error raised instead of an answer that could not be proven."""


class CertificationError(RuntimeError):
    """A crossing could not be solved and verified; nothing unverified is returned."""
