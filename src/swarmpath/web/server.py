"""Starting the web app with uvicorn: what ``swarmpath serve`` runs."""

from __future__ import annotations

import ipaddress
import os
import socket
from pathlib import Path

from ..errors import InputError, SwarmpathError
from .settings import WebSettings

#: Host names a loopback server answers to.
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1", "[::1]")


def is_loopback(host: str) -> bool:
    """Whether ``host`` only accepts connections from this machine."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def check_port(host: str, port: int) -> None:
    """Raise one :class:`~swarmpath.errors.InputError` naming ``--port`` when nothing can listen on
    ``host``:``port`` now (another server holds it, or the address is not this machine's)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as uvicorn binds
        try:
            s.bind((host.strip("[]"), port))
        except OSError as e:
            raise InputError(f"cannot listen on {host}:{port}: {e.strerror or e}; give another --port "
                             "(or --host)", source="--port") from None


def serve(host: str = "127.0.0.1", port: int = 8000, *, data_dir: str | os.PathLike | None = None,
          settings: WebSettings | None = None, log_level: str = "warning", echo=print) -> None:
    """Serve the web app until interrupted.

    Parameters
    ----------
    host : str
        Address to bind; the default ``127.0.0.1`` accepts only local connections.
    port : int
        TCP port, 1..65535.
    data_dir : path, optional
        The server's output area (default: a temporary directory removed on exit).
    settings : WebSettings, optional
        Limits; ``data_dir`` replaces its data directory when given.
    """
    try:
        import uvicorn

        from .api import create_app
    except ImportError as e:
        raise SwarmpathError(f"the web app needs the 'web' extra ({e.name} is missing): "
                             "pip install 'swarmpath[web]'") from None
    if not (isinstance(port, int) and 1 <= port <= 65535):
        raise InputError(f"must be an integer 1..65535, got {port!r}", source="--port")
    check_port(host, port)
    settings = settings or WebSettings()
    if data_dir is not None:
        settings = settings.with_changes(data_dir=Path(data_dir))
    if is_loopback(host) and settings.allowed_hosts is None:
        settings = settings.with_changes(allowed_hosts=LOOPBACK_NAMES + (host.strip("[]"),))
    app = create_app(settings)
    if not is_loopback(host):
        echo(f"warning: serving on {host}: other machines can reach this server; it has no login")
    shown = f"[{host}]" if ":" in host else host
    echo(f"swarmpath web app on http://{shown}:{port}/  (Ctrl+C stops it; outputs in {app.state.data_dir})")
    uvicorn.run(app, host=host, port=port, log_level=log_level)
