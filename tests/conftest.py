"""Shared test settings: hypothesis profiles (``ci`` runs more examples)."""

import os

from hypothesis import HealthCheck, settings

settings.register_profile("dev", max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("ci", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else "dev")


def shared_maps():
    """The folder of the shared benchmark maps: ``shared/maps`` beside the repository
    (as laid for CI), else ``/work/shared/maps``. Tests that need it skip when it is
    missing, except under CI, where its absence is an error."""
    from pathlib import Path

    here = Path(__file__).resolve().parents[1]
    for folder in (here.parent / "shared" / "maps", Path("/work/shared/maps")):
        if (folder / "rmtst01.map").exists():
            return folder
    if os.environ.get("CI"):
        raise RuntimeError(f"the shared benchmark maps are missing (looked beside {here})")
    return here.parent / "shared" / "maps"


SHARED_MAPS = shared_maps()
