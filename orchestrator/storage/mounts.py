"""What the mount table says about a folder: whether it is a mount point (which no rename can replace) and what
kind of filesystem holds it (on a network filesystem ``flock`` is missing or sees one host only)."""

from __future__ import annotations

import os
import re
from pathlib import Path

#: filesystems whose ``flock`` does not work across hosts, or not at all (sshfs and its kin are FUSE)
NETWORK_FILESYSTEMS = frozenset(
    {
        "nfs",
        "nfs4",
        "cifs",
        "smb3",
        "smbfs",
        "ncpfs",
        "afs",
        "ceph",
        "glusterfs",
        "lustre",
        "9p",
        "fuse.sshfs",
        "fuse.rclone",
        "fuse.s3fs",
        "fuse.gcsfuse",
        "fuse.glusterfs",
        "fuse.cephfs",
    }
)
#: filesystems that stack others, where renaming a folder of a lower layer fails (EXDEV)
UNION_FILESYSTEMS = frozenset({"overlay", "aufs", "fuse.unionfs", "fuse.mergerfs"})
_ESCAPE = re.compile(r"\\([0-7]{3})")


def _unescape(field: str) -> str:
    """A path of /proc/self/mountinfo, whose spaces, tabs, newlines and backslashes are octal escapes."""
    return _ESCAPE.sub(lambda match: chr(int(match.group(1), 8)), field)


def mounts() -> list[tuple[str, str]]:
    """(mount point, filesystem type) of every mount this process sees, in the table's order (later ones cover
    earlier ones at the same point); empty where there is no /proc."""
    try:
        lines = Path("/proc/self/mountinfo").read_text().splitlines()
    except OSError:
        return []
    found = []
    for line in lines:
        fields = line.split()
        if "-" not in fields[6:]:
            continue
        separator = fields.index("-", 6)
        found.append((_unescape(fields[4]), fields[separator + 1]))
    return found


def is_mount_point(path: Path) -> bool:
    """Whether ``path`` (resolved) is where a filesystem is mounted: another device than its parent, or in the
    mount table (a bind mount of a folder of the same filesystem has the same device)."""
    path = Path(os.path.realpath(path))
    try:
        if path.stat().st_dev != path.parent.stat().st_dev:
            return True
    except OSError:
        return False
    return str(path) in {point for point, _ in mounts()} or os.path.ismount(path)


def filesystem_of(path: Path) -> str:
    """The type of the filesystem that holds (or would hold) ``path``: 'ext4', 'tmpfs', 'nfs4', ...; '' when the
    mount table cannot be read."""
    path = Path(os.path.realpath(path))
    best, kind = -1, ""
    text = str(path)
    for point, fstype in mounts():
        if (text == point or text.startswith(point.rstrip("/") + "/")) and len(point) >= best:
            best, kind = len(point), fstype
    return kind


def is_network_filesystem(path: Path) -> bool:
    return filesystem_of(path) in NETWORK_FILESYSTEMS
