"""The arena builder as a local web app: draw an arena, run the swarm, watch it live.

``swarmpath serve`` starts it (see :func:`swarmpath.web.server.serve`); the app
is a thin shell over the library (:mod:`swarmpath.web.api`), runs go through
:mod:`swarmpath.web.runs`, and the page is plain HTML, JavaScript and CSS in
``static/`` with no build step. Needs the ``web`` extra:
``pip install 'swarmpath[web]'``.
"""

from __future__ import annotations

from .settings import WebSettings

__all__ = ["WebSettings", "create_app"]


def create_app(settings: WebSettings | None = None):
    """The FastAPI app (see :func:`swarmpath.web.api.create_app`)."""
    from .api import create_app as _create

    return _create(settings)
