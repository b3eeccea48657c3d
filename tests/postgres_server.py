"""A real PostgreSQL server for a test: Debian's binaries, a fresh cluster in a temporary folder, 127.0.0.1 on a
free port, trust authentication for one user; stopped and removed afterwards. Run as root, the server runs as
the `postgres` system user (the server refuses root)."""

from __future__ import annotations

import contextlib
import glob
import os
import pwd
import shutil
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path

from a1studio.processes import free_port

USER = "a1tune"


def server_binaries() -> Path | None:
    """The folder of initdb, pg_ctl and postgres (Debian: /usr/lib/postgresql/N/bin), or None."""
    for folder in sorted(glob.glob("/usr/lib/postgresql/*/bin"), reverse=True):
        if all(Path(folder, tool).is_file() for tool in ("initdb", "pg_ctl", "postgres")):
            return Path(folder)
    initdb = shutil.which("initdb")
    return Path(initdb).resolve().parent if initdb else None


@contextlib.contextmanager
def postgres_server() -> Iterator[str]:
    """Start a server; yield its SQLAlchemy URL (database `postgres`)."""
    binaries = server_binaries()
    if binaries is None:
        raise RuntimeError("PostgreSQL server binaries not found: apt-get install -y postgresql (make test does)")
    folder = Path(tempfile.mkdtemp(prefix="a1studio-postgres-"))
    data, port = folder / "data", free_port()
    as_user: dict = {}
    if os.geteuid() == 0:
        owner = pwd.getpwnam("postgres")
        os.chown(folder, owner.pw_uid, owner.pw_gid)
        as_user = {"user": owner.pw_uid, "group": owner.pw_gid}

    def run(*argv: str) -> None:
        subprocess.run(argv, check=True, capture_output=True, text=True, timeout=120, cwd=folder, **as_user)

    try:
        run(str(binaries / "initdb"), "-D", str(data), "-U", USER, "--auth=trust", "-E", "UTF8")
        run(
            str(binaries / "pg_ctl"),
            "-D",
            str(data),
            "-l",
            str(folder / "server.log"),
            "-w",
            "-t",
            "60",
            "-o",
            f"-c listen_addresses=127.0.0.1 -c port={port} -c unix_socket_directories={folder}",
            "start",
        )
        try:
            yield f"postgresql://{USER}@127.0.0.1:{port}/postgres"
        finally:
            run(str(binaries / "pg_ctl"), "-D", str(data), "-m", "fast", "-w", "stop")
    finally:
        shutil.rmtree(folder, ignore_errors=True)
