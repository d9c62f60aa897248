"""MAVLink 2 message signing for the companion's link (the key, the link id, the timestamp).

Signing makes the autopilot take commands only from holders of a shared 32-byte secret: every
frame carries a link id, a 48-bit timestamp and the first 6 bytes of
SHA-256(key + header + payload + CRC + link id + timestamp). The timestamp counts 10 us units
since 2015-01-01 00:00:00 UTC and must rise on every frame of a stream (link id, system,
component), which is what stops a recorded frame from being replayed. pymavlink does the
cryptography (`MAVLink.signing`); this module holds the set-up and applies it.

The key file holds either 64 hex digits (the key itself) or a passphrase on one line, which
becomes SHA-256(passphrase) exactly as MAVProxy's `signing setup PASSPHRASE` and
`signing key PASSPHRASE` make it: the same passphrase in the ground station and in the file
gives the same key. A key file that group or others can read (or write) is refused: anyone
who can read it can steer the boat.
"""

from __future__ import annotations

import hashlib
import re
import stat
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

SIGNING_EPOCH_UNIX_S = 1_420_070_400
"""2015-01-01 00:00:00 UTC, the zero of MAVLink signing timestamps."""
ACCEPT_UNSIGNED_IDS = frozenset({mavlink.MAVLINK_MSG_ID_RADIO_STATUS,
                                 mavlink.MAVLINK_MSG_ID_RADIO})
"""What ArduPilot still takes unsigned once signing is on (a radio cannot sign its own
status); everything else unsigned or wrongly signed is dropped by the parser."""
_HEX_KEY = re.compile(r"^[0-9a-fA-F]{64}$")


class SigningKeyError(ValueError):
    """The key file cannot be used (missing, empty, too open); the text says the fix."""


def signing_timestamp(unix_s: float) -> int:
    """A signing timestamp (10 us units since 2015-01-01 UTC) for a Unix time."""
    return max(0, int((unix_s - SIGNING_EPOCH_UNIX_S) * 100_000))


def passphrase_key(passphrase: str) -> bytes:
    """The 32-byte key MAVProxy derives from a passphrase (SHA-256 of its ASCII bytes)."""
    return hashlib.sha256(passphrase.encode("ascii")).digest()


def read_key_file(path: Path) -> bytes:
    """The key in `path`; SigningKeyError when it is missing, empty or readable by others."""
    try:
        mode = path.stat().st_mode
    except OSError as exc:
        raise SigningKeyError(f"cannot read {path}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(mode):
        raise SigningKeyError(f"{path} is not a regular file")
    if mode & 0o077:
        raise SigningKeyError(f"{path} is accessible to group or others (mode "
                              f"{stat.S_IMODE(mode):04o}): run `chmod 600 {path}`")
    try:
        text = path.read_text(encoding="ascii").strip()
    except (OSError, UnicodeDecodeError) as exc:
        raise SigningKeyError(f"cannot read {path}: {exc}") from None
    if not text or "\n" in text or any(c.isspace() for c in text):
        raise SigningKeyError(f"{path} must hold one line: 64 hex digits or a passphrase "
                              "without spaces (as MAVProxy's `signing setup` takes it)")
    return bytes.fromhex(text) if _HEX_KEY.match(text) else passphrase_key(text)


@dataclass(frozen=True)
class SigningSetup:
    """Everything the codec needs to sign and to check."""

    key: bytes = field(repr=False)
    link_id: int = 0
    initial_timestamp: int = 0
    """Where this link's timestamps start (from the wall clock at start-up)."""
    require_signed: bool = False
    """Drop frames that are unsigned or wrongly signed (except ACCEPT_UNSIGNED_IDS)."""

    def __post_init__(self) -> None:
        if len(self.key) != 32:
            raise ValueError(f"a signing key is 32 bytes, got {len(self.key)}")
        if not 0 <= self.link_id <= 255:
            raise ValueError(f"link_id must be 0..255, got {self.link_id!r}")
        if not 0 <= self.initial_timestamp < 1 << 48:
            raise ValueError("initial_timestamp must fit in 48 bits")


def apply_signing(mav: Any, setup: SigningSetup) -> None:
    """Sign everything `mav` (a pymavlink MAVLink) sends; check what it receives.

    With `require_signed` an unsigned or wrongly signed frame fails to parse (the codec
    counts it as ``bad_signature``); without, unsigned frames are taken as before, which
    is how a service can sign toward an autopilot that does not check yet.
    """
    accept: Callable[[Any, int], bool]
    if setup.require_signed:
        def accept(_mav: Any, msg_id: int) -> bool:
            return msg_id in ACCEPT_UNSIGNED_IDS
    else:
        def accept(_mav: Any, msg_id: int) -> bool:
            return True
    mav.signing.secret_key = setup.key
    mav.check_signature = _signature_first(mav, setup.key)
    mav.signing.link_id = setup.link_id
    mav.signing.timestamp = max(int(mav.signing.timestamp), setup.initial_timestamp)
    mav.signing.sign_outgoing = True
    mav.signing.allow_unsigned_callback = accept


def _signature_first(mav: Any, key: bytes) -> Callable[[bytearray, int, int], bool]:
    """pymavlink's check with the signature verified before the stream's timestamp moves.

    pymavlink records a frame's timestamp for its stream before it compares the signature,
    so one forged frame stamped far ahead would make every real frame after it "old": a
    stranger without the key could cut the vehicle off. The C library (and so ArduPilot)
    checks the signature first; so does this.
    """
    original = type(mav).check_signature.__get__(mav)  # pymavlink's own, never a wrapper

    def check(msgbuf: bytearray, src_system: int, src_component: int) -> bool:
        if hashlib.sha256(key + bytes(msgbuf[:-6])).digest()[:6] != bytes(msgbuf[-6:]):
            return False
        return bool(original(msgbuf, src_system, src_component))

    return check
