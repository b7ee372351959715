"""Turn what a user types (a standard profile name or a file path) into a Profile."""

from __future__ import annotations

from pathlib import Path

from ..budget import FILE_BYTES
from ..errors import ProfileError
from .profile import Profile, ProfileKind
from .readers import read_profile
from .standard import STANDARD_PROFILES, standard_profile


def load_profile(spec: str | Path, kind: ProfileKind | None = None) -> Profile:
    """A profile from a file (any format the readers detect) or a standard name such as ``S1002``,
    ``60E1`` or ``cone-1/40``; ``kind`` is checked when given."""
    path = Path(spec)
    if path.is_dir():
        raise ProfileError(f"profile {str(spec)!r} is a directory; give a profile file or a standard name")
    if path.is_file():
        FILE_BYTES.check(path.stat().st_size, f"profile file {str(spec)!r}", "give a smaller file")
        try:
            profile = read_profile(path, kind=kind)
        except OSError as exc:
            raise ProfileError(f"cannot read profile file {str(spec)!r}: {exc.strerror or exc}") from None
        except UnicodeDecodeError as exc:
            raise ProfileError(f"profile file {str(spec)!r} is not a text file (byte {exc.start}); give a MiniProf, "
                               "SIMPACK, CSV or two-column text file") from None
    else:
        try:
            profile = standard_profile(str(spec))
        except ProfileError:
            if path.suffix:
                raise ProfileError(f"profile file {str(spec)!r} does not exist") from None
            raise ProfileError(
                f"{str(spec)!r} is neither a file nor a standard profile; standard profiles: "
                + ", ".join(STANDARD_PROFILES)
            ) from None
    if kind is not None and profile.kind is not kind:
        raise ProfileError(f"{str(spec)!r} is a {profile.kind.value} profile, but a {kind.value} profile is needed here")
    return profile
