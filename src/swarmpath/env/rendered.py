"""What both environments do to draw themselves: one :class:`~swarmpath.env.render.SwarmRenderer` of
``self.core``, made on the first :meth:`render` (so an environment that never renders never imports
the drawing code), told of every reset and step, shown after each step in ``"human"`` mode."""

from __future__ import annotations


class Rendered:
    """``render`` and ``close`` of :class:`~swarmpath.env.gym.SwarmGymEnv` and
    :class:`~swarmpath.env.parallel.SwarmParallelEnv` (listed before their library base class)."""

    _renderer = None

    def _rendered_reset(self) -> None:
        if self._renderer is not None:
            self._renderer.reset(self.core)

    def _rendered_step(self) -> None:
        if self._renderer is not None:
            self._renderer.record(self.core)
            if self.render_mode == "human":
                self._renderer.show(self.core)

    def render(self):
        if self.render_mode is None:
            return None
        if self.core.problem is None:
            from gymnasium.error import ResetNeeded

            raise ResetNeeded("nothing to draw yet: call reset() before render()")
        from .render import SwarmRenderer

        if self._renderer is None:
            self._renderer = SwarmRenderer(self.core, fps=self.metadata["render_fps"])
        if self.render_mode == "rgb_array":
            return self._renderer.rgb(self.core)
        self._renderer.show(self.core)
        return None

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
